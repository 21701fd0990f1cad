"""
Pytest fixtures shared by the whole suite.

Every test session reserves its own ROS_DOMAIN_ID (ros-jazzy-domain-coordinator)
and keeps discovery on localhost, so parallel runs on one machine never see
each other's nodes.  Subprocesses started by tests inherit both variables.
The compiled core step (core_kernel, dlc_ros.core.compiled_step) is compiled
once at the start, so no controller started by a test pays the compile.
"""

import os

import pytest

from harness import RosHarness


@pytest.fixture(scope='session', autouse=True)
def ros_domain():
    """Reserve a free ROS domain for this test session."""
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.setdefault('MPLBACKEND', 'Agg')
    try:
        from domain_coordinator import domain_id
    except ImportError:  # pragma: no cover - ROS install without it
        os.environ.setdefault('ROS_DOMAIN_ID', str(100 + os.getpid() % 100))
        yield int(os.environ['ROS_DOMAIN_ID'])
        return
    with domain_id() as did:
        os.environ['ROS_DOMAIN_ID'] = str(did)
        yield did


@pytest.fixture(scope='session', autouse=True)
def compiled_core_step():
    """Compile the numba core step once per session (later processes load the cache)."""
    from dlc_ros.core import compiled_step
    return compiled_step.warm_cache()


@pytest.fixture
def ros(ros_domain):
    """Give a private rclpy context with a spinning executor (RosHarness)."""
    harness = RosHarness(ros_domain)
    try:
        yield harness
    finally:
        harness.close()


@pytest.fixture
def ros_lean(ros_domain):
    """Give a RosHarness spinning the nodes' own executor (dlc_ros.ros.lean_executor)."""
    harness = RosHarness(ros_domain, executor='lean')
    try:
        yield harness
    finally:
        harness.close()
