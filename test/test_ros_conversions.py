"""Message <-> numpy conversions and the diagnostics status board (no spinning)."""

from diagnostic_msgs.msg import DiagnosticStatus
import numpy as np
from sensor_msgs.msg import JointState

from dlc_ros.ros import conversions as cv
from dlc_ros.ros.diagnostics import StatusBoard
from dlc_ros.trajectory.validation import validate_trajectory


def test_trajectory_round_trip():
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.01, 0.1, 20))
    p, v = rng.normal(size=(20, 3)), rng.normal(size=(20, 3))
    msg = cv.trajectory_msg(t, p, v, stamp=cv.sec_to_time(12.5))
    arr = cv.trajectory_arrays(msg)
    np.testing.assert_allclose(arr.times, t, atol=1e-9)
    np.testing.assert_array_equal(arr.positions, p)
    np.testing.assert_array_equal(arr.velocities, v)
    assert arr.stamp == 12.5 and arr.frame_id == 'base' and arr.joint_names == ['tool0']
    assert validate_trajectory(**arr.validation_args()) == (True, '')
    no_vel = cv.trajectory_arrays(cv.trajectory_msg(t, p))
    assert no_vel.velocities is None and set(no_vel.velocity_counts) == {0}


def test_duration_conversion_is_exact_in_nanoseconds():
    d = cv.sec_to_duration(1.999999999)
    assert (d.sec, d.nanosec) == (1, 999999999)
    assert cv.stamp_to_sec(cv.sec_to_time(3.25)) == 3.25


def test_joint_state_mapping_by_name():
    msg = JointState(name=['c', 'x', 'a', 'b'], position=[3.0, 9.0, 1.0, 2.0],
                     velocity=[30.0, 90.0, 10.0, 20.0])
    q, qd, reason = cv.joint_state_arrays(msg, ['a', 'b', 'c'])
    assert reason == ''
    np.testing.assert_array_equal(q, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(qd, [10.0, 20.0, 30.0])
    q, qd, reason = cv.joint_state_arrays(msg, ['a', 'd', 'e'])
    assert q is None and "['d', 'e']" in reason
    short = JointState(name=['a', 'b', 'c'], position=[1.0, 2.0, 3.0], velocity=[])
    assert cv.joint_state_arrays(short, ['a'])[2]


def test_labelled_array():
    msg = cv.labelled_array(['kp', 'cond'], [10.0, 3.5])
    assert [d.label for d in msg.layout.dim] == ['kp', 'cond']
    assert list(msg.data) == [10.0, 3.5]


def test_status_board_keeps_worst_event_until_rendered():
    board = StatusBoard('ctrl', 'ur5e')
    board.set('OK', 'tracking')
    board.event('WARN', 'trajectory rejected: empty', 'rejected_trajectories')
    board.set('OK', 'tracking')
    st = board.render(cv.sec_to_time(1.0)).status[0]
    assert st.level == DiagnosticStatus.WARN and 'rejected' in st.message
    assert st.hardware_id == 'ur5e'
    values = {kv.key: kv.value for kv in st.values}
    assert values['rejected_trajectories'] == '1' and values['status'] == 'OK'
    st = board.render(cv.sec_to_time(1.5)).status[0]
    assert st.level == DiagnosticStatus.OK and st.message == 'tracking'
    board.set('ERROR', 'non-finite')
    assert board.render(cv.sec_to_time(2.0)).status[0].level == DiagnosticStatus.ERROR
