"""Deep-Jacobian learning controller node (executable ``controller``)."""

import sys

from dlc_ros.cli import not_implemented


def main(argv=None):
    """Entry point of ``ros2 run dlc_ros controller``."""
    return not_implemented('controller', 'Deep-Jacobian learning controller node', argv)


if __name__ == '__main__':
    sys.exit(main())
