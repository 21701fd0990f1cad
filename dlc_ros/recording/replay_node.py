"""Play an MCAP back onto topics (executable ``replay``)."""

import sys

from dlc_ros.cli import not_implemented


def main(argv=None):
    """Entry point of ``ros2 run dlc_ros replay``."""
    return not_implemented('replay', 'Play an MCAP back onto topics', argv)


if __name__ == '__main__':
    sys.exit(main())
