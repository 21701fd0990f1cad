"""Collect data near home and pre-train the network (executable ``pretrain``)."""

import sys

from dlc_ros.cli import not_implemented


def main(argv=None):
    """Entry point of ``ros2 run dlc_ros pretrain``."""
    return not_implemented('pretrain', 'Collect data near home and pre-train the network', argv)


if __name__ == '__main__':
    sys.exit(main())
