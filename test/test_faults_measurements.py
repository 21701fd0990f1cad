"""
Faults in the measurements while a trajectory runs (docs/faults.md, rows M1-M8).

Simulator (lockstep) -> FaultRelay -> controller: the relay corrupts the joint
states or poses the controller sees for a while, then stops.  Each test
checks the stated reaction (zeros + status with a reason), that the loop
resumes once the input is valid again, and that no command was ever unsafe.
"""

import copy
import math

from faults_support import duplicates
from harness import wait_for
import numpy as np
import pytest

from dlc_ros.robots.ur5e import JOINT_NAMES

pytestmark = pytest.mark.ros
pytest_plugins = ('faults_support',)  # fixtures make_loop, home_weights


def _set(field, index, value):
    def fault(msg):
        out = copy.deepcopy(msg)
        values = list(getattr(out, field))
        values[index] = value
        setattr(out, field, values)
        return [out]
    return fault


def _drop_joint(name):
    def fault(msg):
        out = copy.deepcopy(msg)
        keep = [i for i, n in enumerate(out.name) if n != name]
        out.name = [out.name[i] for i in keep]
        out.position = [out.position[i] for i in keep]
        out.velocity = [out.velocity[i] for i in keep]
        out.effort = [out.effort[i] for i in keep]
        return [out]
    return fault


def _pose_value(value):
    def fault(msg):
        out = copy.deepcopy(msg)
        out.pose.position.y = value
        return [out]
    return fault


JS_FAULTS = {
    'nan_position': (_set('position', 1, math.nan), 'non-finite'),
    'inf_velocity': (_set('velocity', 2, math.inf), 'non-finite'),
    'missing_joint': (_drop_joint('elbow_joint'), 'elbow_joint'),
}


def _resumes(loop, steps_before):
    """Wait until the loop steps again with non-zero commands, out of ERROR."""
    wait_for(lambda: loop.ctrl.board.counter('steps') > steps_before + 10
             and loop.ctrl.board.status[0] != 'ERROR'
             and np.any(loop.last_command() != 0.0), 30.0, 'the loop to resume')


@pytest.mark.parametrize('kind', sorted(JS_FAULTS))
def test_bad_joint_states_give_zero_and_error_then_resume(make_loop, kind):
    fault, text = JS_FAULTS[kind]
    loop = make_loop(relay=True)
    loop.send_move(duration=2.0)
    loop.tracking()
    loop.relay.js_fault = fault
    board = loop.ctrl.board
    wait_for(lambda: board.counter('rejected_joint_states') >= 1, 30.0, 'a rejection')
    steps = board.counter('steps')
    wait_for(lambda: board.counter('rejected_joint_states') >= 10, 30.0, '10 rejections')
    assert board.counter('steps') == steps  # no motion command while unsafe
    np.testing.assert_array_equal(loop.last_command(), np.zeros(6))
    loop.wait_diag('dlc_controller', 'ERROR', text)
    loop.relay.js_fault = None
    _resumes(loop, steps)
    loop.assert_commands_safe()


@pytest.mark.parametrize('value', [math.nan, math.inf, -math.inf])
def test_non_finite_pose_is_dropped_then_stale_then_resumes(make_loop, value):
    """
    The last valid pose serves until it is pose_max_age old; then zeros + WARN.

    Each dropped pose is an ERROR event on /diagnostics, but the status it
    reports is the one of the steps: WARN once the pose is stale, observed in
    the recorded /diagnostics (not by polling a status that keeps changing).
    """
    loop = make_loop(relay=True)
    loop.send_move(duration=2.0)
    loop.tracking()
    board = loop.ctrl.board
    loop.relay.pose_fault = _pose_value(value)
    wait_for(lambda: board.counter('rejected_poses') >= 10, 30.0, '10 rejected poses')
    loop.wait_diag('dlc_controller', 'ERROR', 'non-finite pose')
    loop.wait_status('dlc_controller', 'WARN', 'older than the joint state')
    steps = board.counter('steps')
    n = board.counter('rejected_poses')
    # a command published before the WARN may still be on its way for a period
    wait_for(lambda: board.counter('rejected_poses') >= n + 2, 30.0, 'more rejected poses')
    first = len(loop.commands)
    wait_for(lambda: board.counter('rejected_poses') >= n + 7, 30.0, 'more rejected poses')
    assert board.counter('steps') == steps  # no step on a stale pose
    stale = np.array([m.data for m in loop.commands.all()[first:]])
    assert len(stale) > 0
    np.testing.assert_array_equal(stale, 0.0)  # every command while stale is zero
    loop.relay.pose_fault = None
    _resumes(loop, steps)
    loop.assert_commands_safe()


def test_reordered_and_extra_joints_are_mapped_by_name(make_loop):
    """A driver listing joints in another order plus a gripper: tracking as usual."""
    order = [5, 2, 0, 4, 1, 3]

    def shuffle(msg):
        out = copy.deepcopy(msg)
        out.name = ['gripper_joint'] + [msg.name[i] for i in order] + ['tool_changer']
        out.position = [0.5] + [msg.position[i] for i in order] + [-3.0]
        out.velocity = [9.0] + [msg.velocity[i] for i in order] + [-9.0]
        out.effort = [0.0] + [msg.effort[i] for i in order] + [0.0]
        return [out]
    loop = make_loop(relay=True)
    loop.relay.js_fault = shuffle
    loop.send_move(offset=(0.0, 0.0, 0.01), duration=1.0)
    loop.tracking()
    loop.run_for(1.5)
    err = loop.errors.last().vector
    assert np.linalg.norm([err.x, err.y, err.z]) < 1e-3  # 10 mm move tracked to < 1 mm
    board = loop.ctrl.board
    assert board.counter('rejected_joint_states') == 0 and board.status[0] != 'ERROR'
    assert list(loop.states.last().name) == list(JOINT_NAMES)  # the sim's order differs
    wrists = np.array([m.data[3:] for m in loop.commands.all()])
    np.testing.assert_array_equal(wrists, 0.0)
    loop.assert_commands_safe()


def test_burst_of_ten_times_the_rate_is_survived(make_loop):
    """
    Every joint state and pose arrives 10 times (same stamp) for a while.

    Realtime simulator: repeats are refused (dt = 0 below dt_min, WARN, not
    answered: the last command stands); the one fresh copy per period is
    stepped, so the arm keeps following the trajectory, and all is normal
    after the burst.
    """
    loop = make_loop(relay=True, sim=dict(mode='realtime'))
    loop.send_move(duration=3.0)
    loop.tracking()
    board = loop.ctrl.board
    loop.relay.js_fault = loop.relay.pose_fault = duplicates(10)
    n0 = loop.relay.forwarded
    wait_for(lambda: loop.relay.forwarded > n0 + 30, 30.0, '30 periods of burst')
    loop.relay.js_fault = loop.relay.pose_fault = None
    assert board.counter('rejected_dt') > 0
    loop.wait_diag('dlc_controller', 'WARN', 'dt_min')
    steps = board.counter('steps')
    assert steps > 0
    _resumes(loop, steps)
    loop.assert_commands_safe()
