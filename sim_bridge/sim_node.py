"""MuJoCo UR5e simulator node (executable ``sim``)."""

import sys

from dlc_ros.cli import not_implemented


def main(argv=None):
    """Entry point of ``ros2 run dlc_ros sim``."""
    return not_implemented('sim', 'MuJoCo UR5e simulator node', argv)


if __name__ == '__main__':
    sys.exit(main())
