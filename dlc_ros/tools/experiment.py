"""Run the paper experiment in simulation (executable ``experiment``)."""

import sys

from dlc_ros.cli import not_implemented


def main(argv=None):
    """Entry point of ``ros2 run dlc_ros experiment``."""
    return not_implemented('experiment', 'Run the paper experiment in simulation', argv)


if __name__ == '__main__':
    sys.exit(main())
