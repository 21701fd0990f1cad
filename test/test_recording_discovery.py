"""Record-all mode: topics appearing later are picked up, QoS follows the publishers."""

from harness import wait_for
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray, String
import yaml

from dlc_ros.recording.reader import read_recording
from dlc_ros.recording.recorder import Recorder

pytestmark = pytest.mark.ros


def test_all_topics_latched_and_late_best_effort(ros, tmp_path):
    node = ros.node('pubs')
    latched = node.create_publisher(
        String, '/latched', QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    latched.publish(String(data='published before the recorder started'))
    rec = Recorder(ros.node('rec'), tmp_path / 'all.mcap', discovery_period=0.1).start()
    wait_for(lambda: '/latched' in rec.topics, 10, '/latched discovered')
    late = node.create_publisher(Float64MultiArray, '/late',
                                 QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT))
    wait_for(lambda: '/late' in rec.topics and late.get_subscription_count(), 10, '/late')
    # Best effort may drop on the wire; keep publishing until the recorder has some.
    wait_for(lambda: late.publish(Float64MultiArray(data=[1.0])) or rec.received()['/late'] >= 3,
             10, 'late messages')
    wait_for(lambda: rec.received()['/latched'] == 1, 10, 'the latched message')
    counts = rec.stop()
    assert all(c.received == c.written for c in counts.values())

    run = read_recording(tmp_path / 'all.mcap')
    assert run.complete
    assert run.counts()['/late'] == counts['/late'].written >= 3
    (latched_msg,) = [m for m in run.messages if m.topic == '/latched']
    assert b'published before the recorder started' in latched_msg.data
    qos = {c.topic: yaml.safe_load(c.metadata['offered_qos_profiles'])[0]
           for c in run.channels.values()}
    assert qos['/latched']['durability'] == 'transient_local'
    assert qos['/late']['reliability'] == 'best_effort'
