"""
In-process taps (record_tap): a node's own per-step outputs in a spool, merged by the recorder.

The spool must hold every message published through it, with what the
recorder stores (schema text, offered QoS, type hash, publish time = header
stamp), the message still go to live subscribers, a cut spool read up to
its last whole record, and the recorder leave the tapped topics alone and
copy the spool into one recording that mcap and rosbags read.
"""

from pathlib import Path

from harness import wait_for
from mcap.reader import make_reader
import pytest
from recording_support import sample_messages, TOPICS, values
from rclpy.serialization import deserialize_message
from rosbags.highlevel import AnyReader
import yaml

from dlc_ros.recording import msgdefs
from dlc_ros.recording.recorder import Recorder
from dlc_ros.recording.tap import read_spool, Tap, TapError, tapped_topics
from dlc_ros.ros import cdr

N = 20
JS, POSE, STATE = '/joint_states', '/tcp_pose_broadcaster/pose', '/dlc_controller/learning_state'
pytestmark = pytest.mark.ros


def _serialized(topic, i):
    """Return message ``i`` of a tapped topic as the nodes build it (dlc_ros.ros.cdr)."""
    if topic == JS:
        return cdr.JointStateTemplate(['a', 'b', 'c']).fill(
            1000 + i, 1000 * i + 7, [0.1 * i, -0.2, 0.3], [float(i), 2.0, -3.5], [0.0] * 3)
    if topic == POSE:
        return cdr.pose_stamped('base').fill((0.25, -0.5 * i, 0.5, 0.0, 0.0, 0.0, 1.0),
                                             1000 + i, 1000 * i + 7)
    return cdr.float64_multi_array(2, [('kp', 1, 1), ('damped', 1, 1)]).fill((10.0 + i, 1.0))


def _tapped(ros, path, topics):
    node = ros.node('tapping')
    tap = Tap(path)
    pubs = {t: tap.wrap(node.create_publisher(TOPICS[t][0], t, 50), TOPICS[t][1], node)
            for t in topics}
    return node, tap, pubs


def test_tap_holds_every_message_and_publishes_only_to_live_readers(ros, tmp_path):
    path = tmp_path / 'node.tap'
    _, tap, pubs = _tapped(ros, path, [JS, STATE])
    assert all(p.get_subscription_count() == 1 for p in pubs.values())  # the tap itself
    got = []
    ros.node('viewer').create_subscription(TOPICS[JS][0], JS, got.append, 50)
    wait_for(lambda: pubs[JS].get_subscription_count() == 2, 10, 'the live subscription')
    sent = {t: [] for t in pubs}
    for i in range(N):
        for topic, pub in pubs.items():
            data = _serialized(topic, i)
            pub.publish(data)
            sent[topic].append(data)
    wait_for(lambda: len(got) == N, 10, 'the live subscription to get every joint state')
    assert [m.position[0] for m in got] == [0.1 * i for i in range(N)]
    assert tap.close() == {JS: N, STATE: N}

    channels, messages, complete = read_spool(path)
    assert complete
    topics = {cid: meta['topic'] for cid, meta in channels.items()}
    assert {t: [m[3] for m in messages if topics[m[0]] == t] for t in sent} == sent
    # publish time = header stamp, as the recorder writes it
    assert [m[2] for m in messages if topics[m[0]] == JS] == [
        (1000 + i) * 10**9 + 1000 * i + 7 for i in range(N)]
    for meta in channels.values():
        assert meta['type'] == TOPICS[meta['topic']][1]
        assert meta['type_hash'].startswith('RIHS01_')
        assert meta['definition'] == msgdefs.full_definition(meta['type'])
        assert [q['reliability'] for q in yaml.safe_load(meta['qos'])] == ['reliable']


def test_a_cut_spool_reads_up_to_its_last_whole_record(ros, tmp_path):
    path = tmp_path / 'node.tap'
    _, tap, pubs = _tapped(ros, path, [JS])
    for i in range(N):
        pubs[JS].publish(_serialized(JS, i))
    tap.close()
    data = path.read_bytes()
    path.write_bytes(data[:-30])  # a node killed while writing: no end record, a cut message
    channels, messages, complete = read_spool(path)
    assert not complete and len(messages) == N - 1 and len(channels) == 1
    path.write_bytes(b'not a spool')
    with pytest.raises(TapError):
        read_spool(path)


def test_recorder_leaves_tapped_topics_and_merges_the_tap(ros, tmp_path):
    tap_path, run = tmp_path / 'controller.tap', tmp_path / 'run.mcap'
    node, tap, tapped = _tapped(ros, tap_path, [JS, POSE])
    plain = node.create_publisher(TOPICS[STATE][0], STATE, 50)
    rec = Recorder(ros.node('rec'), run, topics=[JS, POSE, STATE], exclude=[JS, POSE],
                   chunk_size=4096, flush_period=0.2).start()
    wait_for(lambda: rec.topics == [STATE], 10, 'the recorder to subscribe the plain topic')
    wait_for(lambda: plain.get_subscription_count() == 1, 10, 'matching')
    sent = {t: [] for t in (JS, POSE, STATE)}
    for i in range(N):
        for topic, pub in tapped.items():
            pub.publish(_serialized(topic, i))
            sent[topic].append(deserialize_message(_serialized(topic, i), TOPICS[topic][0]))
        msg = sample_messages(STATE, i)
        plain.publish(msg)
        sent[STATE].append(msg)
    sent = {t: [values(m) for m in msgs] for t, msgs in sent.items()}
    wait_for(lambda: rec.received() == {STATE: N}, 10, 'every plain message')
    assert rec.topics == [STATE]  # the tapped topics were never subscribed
    tap.close()
    assert rec.merge(tap_path) == (2 * N, True)
    counts = rec.stop()
    assert {t: (c.received, c.written) for t, c in counts.items()} == {
        t: (N, N) for t in (JS, POSE, STATE)}

    with open(run, 'rb') as stream:
        summary = make_reader(stream).get_summary()
    assert sum(summary.statistics.channel_message_counts.values()) == 3 * N
    with AnyReader([Path(run)]) as bag:
        got = {t: [] for t in sent}
        for conn, _, raw in bag.messages():
            got[conn.topic].append(values(bag.deserialize(raw, conn.msgtype)))
    assert got == sent


def test_recorder_excludes_tapped_patterns(ros, tmp_path):
    rec = Recorder(ros.node('rec'), tmp_path / 'run.mcap', exclude=tapped_topics())
    for topic in ('/forward_velocity_controller/commands', '/dlc_controller/estimated_error/l2',
                  '/joint_states', '/sim/jacobian', '/clock'):
        assert not rec._wants(topic), topic
    for topic in ('/diagnostics', '/dlc_controller/trajectory', '/sim/markers'):
        assert rec._wants(topic), topic


def test_a_spool_that_cannot_be_written_stops_the_tap_not_the_publisher(ros):
    # /dev/full: every write fails with ENOSPC, as on a full disk
    errors, got = [], []
    node = ros.node('tapping_full')
    tap = Tap('/dev/full', on_error=errors.append)
    pub = tap.wrap(node.create_publisher(TOPICS[JS][0], JS, 50), TOPICS[JS][1], node)
    assert tap.failed and len(errors) == 1 and 'No space left' in errors[0]
    ros.node('viewer_full').create_subscription(TOPICS[JS][0], JS, got.append, 50)
    wait_for(lambda: pub.get_subscription_count() == 2, 10, 'the live subscription')
    for i in range(N):
        pub.publish(_serialized(JS, i))   # no OSError reaches the caller
    wait_for(lambda: len(got) == N, 10, 'the live subscription to get every joint state')
    assert tap.close() == {JS: 0} and len(errors) == 1
