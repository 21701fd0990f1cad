"""Command-line plumbing shared by the package's executables."""

import argparse
import sys


def split_ros_args(argv=None):
    """Split ``argv`` into (own arguments, ROS arguments incl. --ros-args)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if '--ros-args' in argv:
        i = argv.index('--ros-args')
        return argv[:i], argv[i:]
    return argv, []


def parse(parser: argparse.ArgumentParser, argv=None):
    """Parse the executable's own arguments; return (namespace, ros_args)."""
    own, ros_args = split_ros_args(argv)
    return parser.parse_args(own), ros_args
