"""Benchmark every controller (executable ``benchmark``)."""

import sys

from dlc_ros.cli import not_implemented


def main(argv=None):
    """Entry point of ``ros2 run dlc_ros benchmark``."""
    return not_implemented('benchmark', 'Benchmark every controller', argv)


if __name__ == '__main__':
    sys.exit(main())
