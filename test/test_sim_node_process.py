"""The ``sim`` executable as a process: starts, publishes, stops on SIGINT, refuses bad params."""

import subprocess
import sys

from harness import Collector, NodeProcess, wait_for
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState


def test_sim_process_publishes_and_stops(ros, tmp_path):
    """The realtime sim process publishes /joint_states and exits 0 on SIGINT."""
    got = Collector()
    ros.node('probe').create_subscription(JointState, '/joint_states', got,
                                          qos_profile_sensor_data)
    proc = NodeProcess('sim_bridge.sim_node', ros_args=['-p', 'mode:=realtime'],
                       log_path=tmp_path / 'sim.log')
    try:
        wait_for(lambda: len(got) > 20, 30.0, '/joint_states from the sim process')
    finally:
        rc = proc.stop()
    assert rc == 0, (tmp_path / 'sim.log').read_text()


def test_invalid_parameter_exits_with_reason():
    """An out-of-range parameter is refused at start with a message naming it."""
    res = subprocess.run([sys.executable, '-m', 'sim_bridge.sim_node', '--ros-args',
                          '-p', 'pose_drop_probability:=2.0'],
                         capture_output=True, text=True, timeout=30)
    assert res.returncode == 2
    assert 'pose_drop_probability' in res.stderr
