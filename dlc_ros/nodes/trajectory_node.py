"""Desired trajectory publisher (executable ``trajectory``)."""

import sys

from dlc_ros.cli import not_implemented


def main(argv=None):
    """Entry point of ``ros2 run dlc_ros trajectory``."""
    return not_implemented('trajectory', 'Desired trajectory publisher', argv)


if __name__ == '__main__':
    sys.exit(main())
