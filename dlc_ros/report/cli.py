"""MCAP to metrics JSON and figures (executable ``report``)."""

import sys

from dlc_ros.cli import not_implemented


def main(argv=None):
    """Entry point of ``ros2 run dlc_ros report``."""
    return not_implemented('report', 'MCAP to metrics JSON and figures', argv)


if __name__ == '__main__':
    sys.exit(main())
