"""ROS domain for tools that start their own nodes (experiment, benchmarks)."""

import contextlib
import os


@contextlib.contextmanager
def ros_domain():
    """
    Use the caller's ROS_DOMAIN_ID, or reserve a free one for the block.

    Discovery is kept on localhost unless the caller chose otherwise, so a
    tool's child processes never meet another run's nodes on this machine.
    Yields the domain id; a reserved id is released (and the variable
    removed) when the block ends.
    """
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    if 'ROS_DOMAIN_ID' in os.environ:
        yield int(os.environ['ROS_DOMAIN_ID'])
        return
    from domain_coordinator import domain_id
    with domain_id() as did:
        os.environ['ROS_DOMAIN_ID'] = str(did)
        try:
            yield did
        finally:
            del os.environ['ROS_DOMAIN_ID']
