"""
No motion nobody asked for (docs/faults.md, rows H1-H5).

A joint-state clock that jumps backwards, ``/sim/reset`` and a watchdog
recovery each drop the trajectory: zero commands, the arm holds where it is,
/diagnostics says why, and nothing moves until a new trajectory is sent (which
then works).  ``~/reset`` clears a latched guard without reloading the weights.
The simulator restart is row R1 (test_faults_restarts.py).
"""

import copy

from faults_support import stamp_sec
from harness import wait_for
import numpy as np
import pytest
from std_srvs.srv import Trigger

from dlc_ros.robots.ur5e import HOME_Q, tool0_position
from dlc_ros.ros import conversions as cv

pytestmark = pytest.mark.ros
pytest_plugins = ('faults_support',)  # fixtures make_loop, home_weights


def _call(loop, name):
    client = loop.probe.create_client(Trigger, name)
    assert client.wait_for_service(timeout_sec=30.0), name
    future = client.call_async(Trigger.Request())
    wait_for(future.done, 30.0, f'{name} response')
    return future.result()


def _q(loop):
    return np.array(loop.states.last().position)


def assert_holds(loop, seconds=1.0):
    """Check that from now on every command is zero and the arm stays where it is."""
    n = len(loop.commands)
    loop.run_for(0.1)  # the servos settle on the zero command
    q0 = _q(loop)
    loop.run_for(seconds)
    cmds = np.array([m.data for m in loop.commands.all()[n:]])
    assert len(cmds) > 10 and not np.any(cmds), 'a non-zero command while holding'
    np.testing.assert_allclose(_q(loop), q0, atol=1e-4)


def assert_new_trajectory_works(loop):
    """Check that a new move from the measured position is tracked to within 1 mm."""
    ctrl = loop.ctrl
    steps = ctrl.board.counter('steps')
    x = np.array(tool0_position(_q(loop)))
    loop.send_move(offset=(0.0, 0.01, 0.0), duration=1.0, start=x)
    wait_for(lambda: ctrl.board.counter('steps') > steps + 20, 30.0, 'tracking again')
    loop.run_for(1.5)
    err = loop.errors.last().vector
    assert np.linalg.norm([err.x, err.y, err.z]) < 1e-3
    assert ctrl.board.status[0] != 'ERROR', ctrl.board.status


def test_clock_jumping_backwards_drops_the_trajectory(make_loop):
    """H1: the joint-state clock jumps back 100 s in the middle of a move."""
    loop = make_loop(relay=True)
    offset = [100.0]

    def shifted(msg):
        out = copy.deepcopy(msg)
        out.header.stamp = cv.sec_to_time(stamp_sec(msg) + offset[0])
        return [out]
    loop.relay.js_fault = loop.relay.pose_fault = shifted
    loop.send_move(offset=(0.0, 0.0, -0.05), duration=3.0)
    loop.tracking()
    loop.run_for(0.5)
    board = loop.ctrl.board
    offset[0] = 0.0
    wait_for(lambda: board.counter('dropped_trajectories') == 1, 30.0, 'the drop')
    st = loop.wait_status('dlc_controller', 'WARN', 'trajectory dropped')
    print('held:', loop.diag.all()[st].status[0].values)
    loop.wait_diag('dlc_controller', 'WARN', 'clock jumped backwards by 99.9')
    assert_holds(loop, 1.0)
    assert not loop.ctrl.tracker.active
    assert_new_trajectory_works(loop)
    loop.assert_commands_safe()


def test_sim_reset_drops_the_trajectory(make_loop):
    """H2: /sim/reset puts the arm back at home: it stays there (no drive back)."""
    loop = make_loop()
    loop.send_move(offset=(0.0, 0.0, -0.05), duration=1.0)
    loop.tracking()
    loop.run_for(1.5)  # holding the final point, 5 cm below home
    board = loop.ctrl.board
    res = _call(loop, '/sim/reset')
    assert res.success, res.message
    wait_for(lambda: np.allclose(_q(loop), HOME_Q, atol=1e-3), 30.0, 'the arm at home')
    wait_for(lambda: board.counter('dropped_trajectories') == 1, 30.0, 'the drop')
    loop.wait_diag('dlc_controller', 'WARN', 'robot reset or moved')
    assert_holds(loop, 1.5)
    np.testing.assert_allclose(_q(loop), HOME_Q, atol=1e-3)  # still where the reset put it
    assert_new_trajectory_works(loop)
    loop.assert_commands_safe()


def test_watchdog_recovery_does_not_resume(make_loop):
    """H3: the measurements stop (> 2 s) mid-move, the robot goes on: the move stays dropped."""
    loop = make_loop(relay=True)  # watchdog 2 s (faults_support.CONTROLLER)
    loop.send_move(offset=(0.0, 0.0, -0.05), duration=3.0)
    loop.tracking()
    loop.run_for(0.5)
    board = loop.ctrl.board
    loop.relay.js_fault = loop.relay.pose_fault = lambda msg: []
    loop.wait_diag('dlc_controller', 'WARN', 'watchdog', after=len(loop.diag))
    t_gap = loop.sim_time()
    # the lockstep simulator goes on (lockstep_timeout) while the controller is blind
    wait_for(lambda: loop.sim_time() > t_gap + 0.2, 30.0, 'the robot going on')
    loop.relay.js_fault = loop.relay.pose_fault = None
    wait_for(lambda: board.counter('dropped_trajectories') == 1, 30.0, 'the drop')
    loop.wait_status('dlc_controller', 'WARN', 'trajectory dropped (no ')
    loop.wait_diag('dlc_controller', 'WARN', 'clock moved on')
    assert_holds(loop, 1.5)
    assert_new_trajectory_works(loop)
    loop.assert_commands_safe()


def test_pose_outage_drops_the_trajectory(make_loop):
    """H3c: only the pose stops (> 2 s) while the joint states go on: dropped."""
    loop = make_loop(relay=True)
    loop.send_move(offset=(0.0, 0.0, -0.05), duration=3.0)
    loop.tracking()
    board = loop.ctrl.board
    loop.relay.pose_fault = lambda msg: []
    loop.wait_diag('dlc_controller', 'WARN', 'no pose for', after=len(loop.diag))
    loop.relay.pose_fault = None
    wait_for(lambda: board.counter('dropped_trajectories') == 1, 30.0, 'the drop')
    loop.wait_diag('dlc_controller', 'WARN', 'the pose clock moved on')
    assert_holds(loop, 1.0)
    loop.assert_commands_safe()


def test_stalled_world_resumes_after_the_watchdog(make_loop):
    """H3b: no joint state for the watchdog's timeout, but the robot's clock stood still."""
    loop = make_loop(relay=True, sim=dict(lockstep_timeout=60.0))
    loop.send_move(offset=(0.0, 0.0, -0.02), duration=3.0)
    loop.tracking()
    board = loop.ctrl.board
    # the relay swallows one state: the lockstep simulator waits for its answer (a
    # stall of the whole loop, as on an overloaded machine)
    loop.relay.js_fault = lambda msg: []
    loop.wait_diag('dlc_controller', 'WARN', 'watchdog', after=len(loop.diag))
    loop.relay.js_fault = None
    loop.sim._publish_state()  # what the lockstep simulator re-sends on its timeout
    steps = board.counter('steps')
    wait_for(lambda: board.counter('steps') > steps + 20, 30.0, 'stepping on')
    assert board.counter('dropped_trajectories') == 0 and loop.ctrl.tracker.started
    loop.assert_commands_safe()


def test_reset_clears_the_latch_of_a_far_point_and_keeps_the_weights(make_loop):
    """H4: the issue's 2 m point (reach check off) latches the guard; ~/reset recovers."""
    loop = make_loop(controller=dict(check_reach=False, command_norm_limit=2.0))
    loop.send_move(duration=0.5)
    loop.tracking()
    loop.run_for(0.6)
    ctrl = loop.ctrl
    loop.send_trajectory([0.0], [tool0_position(HOME_Q) + [2.0, 0.0, 0.0]])
    wait_for(lambda: 'command_norm_limit' in ctrl.core.fault, 30.0, 'the latched guard')
    loop.wait_status('dlc_controller', 'ERROR', 'command_norm_limit')
    q = HOME_Q[:3] + 0.05
    j_latched = ctrl.core.jacobian(q)
    res = _call(loop, '/dlc_controller/reset')
    assert res.success and 'cleared latched fault' in res.message, res.message
    print(res.message)
    assert ctrl.core.fault == '' and not ctrl.tracker.active
    np.testing.assert_array_equal(ctrl.core.jacobian(q), j_latched)  # nothing reloaded
    loop.wait_status('dlc_controller', 'OK', 'after ~/reset')
    assert_holds(loop, 0.5)
    # the next trajectory starts from the measured position, not the far set-point
    assert_new_trajectory_works(loop)
    loop.assert_commands_safe()
