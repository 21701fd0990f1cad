"""
Recorder round trip: real publishers -> Recorder -> MCAP, read back independently.

The file is read with ``mcap`` (+ mcap-ros2 decoder) and with ``rosbags``
(an independent rosbag2 implementation that parses the stored schema text),
and must give the published values, with ros2 bag's layout.
"""

from pathlib import Path

from harness import wait_for
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import pytest
from recording_support import sample_messages, TOPICS, values
from rosbags.highlevel import AnyReader
import yaml

from dlc_ros.recording.recorder import Recorder

N = 25
pytestmark = pytest.mark.ros


def _record(ros, path):
    pub_node = ros.node('publishers')
    pubs = {t: pub_node.create_publisher(cls, t, 50) for t, (cls, _) in TOPICS.items()}
    rec = Recorder(ros.node('rec'), path, topics=list(TOPICS),
                   metadata={'dlc_ros': {'variant': 'region', 'lap_period': 20}},
                   chunk_size=4096, flush_period=0.2).start()
    wait_for(lambda: len(rec.topics) == len(TOPICS), 10, 'recorder subscriptions')
    wait_for(lambda: all(p.get_subscription_count() for p in pubs.values()), 10, 'matching')
    sent = {t: [] for t in TOPICS}
    for i in range(N):
        for topic, pub in pubs.items():
            msg = sample_messages(topic, i)
            pub.publish(msg)
            sent[topic].append(values(msg))
    wait_for(lambda: all(n == N for n in rec.received().values()), 10, 'every message')
    return rec.stop(), sent


def test_recording_read_back_by_mcap_and_rosbags(ros, tmp_path):
    path = tmp_path / 'run.mcap'
    counts, sent = _record(ros, path)
    assert {t: (c.received, c.written) for t, c in counts.items()} == {t: (N, N) for t in TOPICS}

    with open(path, 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        header, summary = reader.get_header(), reader.get_summary()
        assert header.profile == 'ros2'
        got = {t: [] for t in TOPICS}
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            got[channel.topic].append(values(decoded))
            if channel.topic == '/joint_states':  # publish_time = header stamp
                assert message.publish_time == decoded.header.stamp.sec * 10**9 + \
                    decoded.header.stamp.nanosec
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    assert got == sent
    assert metadata['dlc_ros'] == {'variant': 'region', 'lap_period': '20'}
    assert sum(summary.statistics.channel_message_counts.values()) == N * len(TOPICS)
    for channel in summary.channels.values():
        schema = summary.schemas[channel.schema_id]
        assert schema.name == TOPICS[channel.topic][1]
        assert (schema.encoding, channel.message_encoding) == ('ros2msg', 'cdr')
        assert channel.metadata['topic_type_hash'].startswith('RIHS01_')
        offered = yaml.safe_load(channel.metadata['offered_qos_profiles'])
        assert offered and all(q['reliability'] == 'reliable' for q in offered)
        assert all(q['durability'] == 'volatile' for q in offered)
        assert offered[0]['deadline'] == {'sec': 9223372036, 'nsec': 854775807}
    js = next(s for s in summary.schemas.values() if s.name == 'sensor_msgs/msg/JointState')
    text = js.data.decode()
    assert text.startswith('# This is a message that holds data')
    assert '\n' + '=' * 80 + '\nMSG: std_msgs/Header\n' in text
    assert '\nMSG: builtin_interfaces/Time\n' in text

    with AnyReader([Path(path)]) as bag:
        assert {c.topic: c.msgcount for c in bag.connections} == {t: N for t in TOPICS}
        got = {t: [] for t in TOPICS}
        for conn, _, raw in bag.messages():
            got[conn.topic].append(values(bag.deserialize(raw, conn.msgtype)))
        assert got == sent
        qos = bag.connections[0].ext.offered_qos_profiles[0]
        assert qos.reliability.name == 'RELIABLE'
