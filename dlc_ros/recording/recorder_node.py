"""Record topics to MCAP (executable ``recorder``)."""

import sys

from dlc_ros.cli import not_implemented


def main(argv=None):
    """Entry point of ``ros2 run dlc_ros recorder``."""
    return not_implemented('recorder', 'Record topics to MCAP', argv)


if __name__ == '__main__':
    sys.exit(main())
