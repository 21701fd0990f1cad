"""dlc_ros.ros.cdr writes what rclpy reads and reads what rclpy writes."""

import math
import struct

from geometry_msgs.msg import PointStamped, PoseStamped, Vector3Stamped
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from dlc_ros.ros import cdr

NAMES = ['shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint', 'wrist_1_joint',
         'wrist_2_joint', 'wrist_3_joint']


def test_float64_multi_array_with_labelled_layout():
    labels = ['kp', 'cond', 'a', 'bb', 'ccc']
    tpl = cdr.float64_multi_array(5, [(lb, 1, 1) for lb in labels])
    for values in ([1.0, -2.5, 3e-9, 0.0, 7.0], [math.inf, -0.0, 1e300, 2.0, -1.0]):
        msg = deserialize_message(tpl.fill(values), Float64MultiArray)
        assert list(msg.data) == values
        assert [(d.label, d.size, d.stride) for d in msg.layout.dim] == [
            (lb, 1, 1) for lb in labels]
        assert msg.layout.data_offset == 0


def test_float64_multi_array_plain_and_empty():
    assert list(deserialize_message(cdr.float64_multi_array(6).fill([0.5] * 6),
                                    Float64MultiArray).data) == [0.5] * 6
    assert list(deserialize_message(cdr.float64_multi_array(0).fill([]),
                                    Float64MultiArray).data) == []


@pytest.mark.parametrize('msg_type', [PointStamped, Vector3Stamped])
@pytest.mark.parametrize('frame', ['base', 'bas', '', 'a_longer_frame'])
def test_xyz_stamped(msg_type, frame):
    tpl = cdr.xyz_stamped(frame)
    msg = deserialize_message(tpl.fill((1.5, -2.0, 3.25), 12, 345), msg_type)
    xyz = msg.point if msg_type is PointStamped else msg.vector
    assert (xyz.x, xyz.y, xyz.z) == (1.5, -2.0, 3.25)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id) == (
        12, 345, frame)


def test_pose_stamped_both_ways():
    tpl = cdr.pose_stamped('base')
    values = (0.1, 0.2, 0.3, 0.0, 0.70710678, 0.0, 0.70710678)
    msg = deserialize_message(tpl.fill(values, 3, 4_000_000), PoseStamped)
    p, o = msg.pose.position, msg.pose.orientation
    assert (p.x, p.y, p.z, o.x, o.y, o.z, o.w) == values
    assert msg.header.frame_id == 'base'
    msg.header.frame_id = 'tool0_frame'
    msg.header.stamp.sec, msg.header.stamp.nanosec = 2_000_000_000, 999_999_999
    stamp, frame, got = cdr.pose_stamped_values(serialize_message(msg))
    assert stamp == (2_000_000_000, 999_999_999) and frame == 'tool0_frame'
    assert got == values


def test_clock():
    msg = deserialize_message(cdr.clock().fill((), 7, 8), Clock)
    assert (msg.clock.sec, msg.clock.nanosec) == (7, 8)


def test_joint_state_template():
    tpl = cdr.JointStateTemplate(NAMES)
    q, qd, tau = [0.1 * i for i in range(6)], [-1.0] * 6, [2.0 ** i for i in range(6)]
    msg = deserialize_message(tpl.fill(5, 6, q, qd, tau), JointState)
    assert list(msg.name) == NAMES
    assert list(msg.position) == q and list(msg.velocity) == qd and list(msg.effort) == tau
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (5, 6)
    only = cdr.JointStateTemplate(['x', 'yy'], 'base', fields=('position',))
    msg = deserialize_message(only.fill(1, 2, [3.0, 4.0]), JointState)
    assert list(msg.position) == [3.0, 4.0] and len(msg.velocity) == len(msg.effort) == 0
    assert msg.header.frame_id == 'base'


def test_joint_state_decoder_reads_rclpy_messages():
    dec = cdr.JointStateDecoder()
    cases = [
        JointState(name=NAMES, position=[0.1] * 6, velocity=[0.2] * 6, effort=[0.3] * 6),
        JointState(name=NAMES, position=[0.4] * 6, velocity=[0.5] * 6),   # no effort
        JointState(name=NAMES[::-1], position=[1.0] * 6, velocity=[2.0] * 6),
        JointState(name=['a', 'bb'], position=[1.0], velocity=[]),         # inconsistent
        JointState(),
        JointState(name=['é'], position=[math.nan], velocity=[math.inf]),
    ]
    for i, msg in enumerate(cases * 2):  # the second pass reuses the decoded names
        msg.header.stamp.sec, msg.header.stamp.nanosec = i, 1000 * i
        msg.header.frame_id = 'f' * (i % 3)
        sec, nsec, frame, names, pos, vel, eff = dec.decode(serialize_message(msg))
        assert (sec, nsec, frame) == (i, 1000 * i, msg.header.frame_id)
        assert names == list(msg.name)
        for got, want in ((pos, msg.position), (vel, msg.velocity), (eff, msg.effort)):
            assert len(got) == len(want)
            assert all(a == b or (math.isnan(a) and math.isnan(b)) for a, b in zip(got, want))


def test_joint_state_decoder_new_names_after_same_length():
    dec = cdr.JointStateDecoder()
    a = JointState(name=['j1', 'j2'], position=[1.0, 2.0], velocity=[0.0, 0.0])
    b = JointState(name=['j2', 'j1'], position=[1.0, 2.0], velocity=[0.0, 0.0])
    assert dec.decode(serialize_message(a))[3] == ['j1', 'j2']
    assert dec.decode(serialize_message(b))[3] == ['j2', 'j1']


def test_float64_multi_array_values_reads_rclpy_messages():
    msg = Float64MultiArray(data=[1.0, -2.0, 3.5])
    msg.layout.dim = [MultiArrayDimension(label='rows', size=1, stride=3),
                      MultiArrayDimension(label='cols', size=3, stride=3)]
    msg.layout.data_offset = 0
    assert cdr.float64_multi_array_values(serialize_message(msg)) == (1.0, -2.0, 3.5)
    assert cdr.float64_multi_array_values(serialize_message(Float64MultiArray())) == ()


@pytest.mark.parametrize('data', [
    b'', b'\x00\x01', b'\x00\x00\x00\x00' + bytes(40),  # big-endian / wrong encapsulation
    b'\x00\x01\x00\x00' + struct.pack('<I', 0xFFFFFFF0),  # absurd count
    b'\x00\x01\x00\x00' + struct.pack('<I', 3) + b'\x00' * 4,  # truncated
])
def test_malformed_messages_raise_cdr_error(data):
    with pytest.raises(cdr.CdrError):
        cdr.float64_multi_array_values(data)
    with pytest.raises(cdr.CdrError):
        cdr.JointStateDecoder().decode(data)
    with pytest.raises(cdr.CdrError):
        cdr.pose_stamped_values(data)


def test_every_truncation_of_a_joint_state_raises_cdr_error():
    data = serialize_message(JointState(name=NAMES, position=[0.1] * 6, velocity=[0.2] * 6,
                                        effort=[0.3] * 6))
    full = cdr.JointStateDecoder().decode(data)
    end = len(cdr.JointStateTemplate(NAMES).fill(0, 0, *([[0.0] * 6] * 3)))
    for n in range(end):
        with pytest.raises(cdr.CdrError):
            cdr.JointStateDecoder().decode(data[:n])
    assert cdr.JointStateDecoder().decode(data[:end]) == full


def test_decoders_read_a_repeated_layout_at_the_same_offsets():
    # the fast path (same size and layout as the last message) gives what the fields give
    names = ['a', 'bb', 'ccc']
    tpl = cdr.JointStateTemplate(names, frame_id='base')
    dec = cdr.JointStateDecoder()
    for i in range(4):
        data = tpl.fill(i, 7 * i, [0.1 * i] * 3, [0.2 * i] * 3, [0.3] * 3)
        assert dec.decode(data) == (i, 7 * i, 'base', names, (0.1 * i,) * 3, (0.2 * i,) * 3,
                                    (0.3,) * 3)
    # same size, other counts (2, 3, 4 values): read by its fields
    other = cdr.JointStateTemplate(names, frame_id='base', fields=('position',))
    w = cdr.Writer()
    w.header('base', 1, 2)
    w.string_seq(names)
    w.double_seq([1.0] * 2)
    w.double_seq([2.0] * 3)
    w.double_seq([3.0] * 4)
    data = w.bytes()
    assert len(data) == len(tpl.fill(0, 0, [0.0] * 3, [0.0] * 3, [0.0] * 3))
    assert dec.decode(data)[4:] == ((1.0,) * 2, (2.0,) * 3, (3.0,) * 4)
    assert dec.decode(other.fill(3, 4, [5.0] * 3))[4:] == ((5.0,) * 3, (), ())
    # other names of the same length: decoded, not taken from the last message
    renamed = cdr.JointStateTemplate(['x', 'yy', 'zzz'], frame_id='base')
    assert dec.decode(renamed.fill(0, 0, [1.0] * 3, [0.0] * 3, [0.0] * 3))[3] == [
        'x', 'yy', 'zzz']
    pose = cdr.pose_stamped('base')
    for i in range(3):
        assert cdr.pose_stamped_values(pose.fill((i, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0), i, 5)) == (
            (i, 5), 'base', (float(i), 2.0, 3.0, 0.0, 0.0, 0.0, 1.0))
    other_frame = cdr.pose_stamped('bose')  # same size, other frame
    assert cdr.pose_stamped_values(other_frame.fill((1.0,) * 7, 0, 0))[1] == 'bose'
    cmd = cdr.float64_multi_array(6)
    for i in range(3):
        assert cdr.float64_multi_array_values(cmd.fill([float(i)] * 6)) == (float(i),) * 6
    labelled = cdr.float64_multi_array(2, [('x', 2, 2)])
    assert cdr.float64_multi_array_values(labelled.fill([1.0, 2.0])) == (1.0, 2.0)
