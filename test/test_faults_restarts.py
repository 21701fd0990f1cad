"""
Nodes killed mid-run (docs/faults.md, rows R1-R3).

The simulator killed and restarted (controller watchdog: zeros + WARN, the
trajectory dropped; nothing moves on the new clock until a new trajectory);
the controller killed while the arm moves (the simulator's command timeout
stops it); the controller killed and restarted from its
autosaved weights (same J_hat); the recorder killed with SIGKILL (the file
reads up to the last flushed chunk).
"""

import signal

from faults_support import PERIOD, stamp_sec
from harness import NodeProcess, wait_for
import numpy as np
import pytest
from recording_support import ENV
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from dlc_ros.core.config import ControllerConfig
from dlc_ros.core.controller import DeepJacobianController
from dlc_ros.recording.reader import read_recording
from dlc_ros.robots.ur5e import HOME_Q
from dlc_ros.ros import conversions as cv

pytestmark = pytest.mark.ros
pytest_plugins = ('faults_support',)  # fixtures make_loop, home_weights


def test_simulator_killed_and_restarted(make_loop):
    """R1: an old trajectory (and one stamped to start later) never plays on the new clock."""
    loop = make_loop(sim_process=True, controller=dict(joint_state_timeout=0.3,
                                                       pose_timeout=0.3))
    loop.send_move(duration=2.0)
    loop.tracking(timeout=60.0)
    loop.run_for(0.5)
    board = loop.ctrl.board
    # the case: a trajectory waiting for a later start when the simulator dies
    t_kill = loop.sim_time()
    later = cv.sec_to_time(t_kill + 1.5)
    loop.send_move(offset=(0.0, 0.0, -0.05), duration=0.5, stamp=later)
    wait_for(lambda: board.counter('accepted_trajectories') == 2, 30.0, 'the stamped move')
    loop.sim_proc.kill()
    n = len(loop.diag)
    loop.wait_diag('dlc_controller', 'WARN', 'watchdog', after=n)
    np.testing.assert_array_equal(loop.last_command(), np.zeros(6))
    assert board.counter('watchdog_zeros') >= 1
    n_cmd, n_states = len(loop.commands), len(loop.states)
    loop.start_sim(process=True)  # its clock starts again at zero, the arm at home
    wait_for(lambda: len(loop.states) > n_states + 5, 60.0, 'the restarted simulator')
    wait_for(lambda: board.counter('dropped_trajectories') == 1, 30.0, 'the drop')
    loop.wait_diag('dlc_controller', 'WARN', 'clock jumped backwards')
    loop.wait_status('dlc_controller', 'WARN', 'trajectory dropped')
    # on the new clock, past the old stamped start: nothing moves
    wait_for(lambda: loop.sim_time() > t_kill + 2.5, 120.0, 'the old start time')
    cmds = np.array([m.data for m in loop.commands.all()[n_cmd:]])
    assert len(cmds) > 10 and not np.any(cmds), 'the old trajectory moved the arm'
    np.testing.assert_allclose(loop.states.last().position, HOME_Q, atol=1e-3)
    assert not loop.ctrl.tracker.active
    # a new trajectory (start now) runs on the new clock
    n = len(loop.errors)
    loop.send_move(duration=1.0)
    wait_for(lambda: sum(stamp_sec(m) < t_kill + 5.0 for m in loop.errors.all()[n:]) > 10,
             60.0, 'steps of a new trajectory on the restarted simulator')
    assert board.status[0] != 'ERROR'
    loop.assert_commands_safe()


def test_controller_killed_while_moving_stops_the_arm(make_loop):
    """The simulator's default command timeout stops the arm when commands stop (R4)."""
    loop = make_loop(controller_process=True, sim=dict(lockstep_timeout=0.01))
    assert loop.sim.p['command_timeout_enabled']
    loop.send_move(offset=(0.0, 0.0, -0.05), duration=2.0)
    wait_for(lambda: loop.states.last() is not None
             and np.abs(loop.states.last().velocity).max() > 0.02, 60.0, 'the arm moving')
    loop.ctrl_proc.kill()  # SIGKILL: no zero command at exit, the last one is non-zero
    wait_for(lambda: loop.sim._timed_out, 30.0, 'simulator command timeout')
    np.testing.assert_array_equal(loop.sim.sim.command, np.zeros(6))
    loop.run_for(0.3)
    q0 = np.array(loop.states.last().position)
    assert np.abs(loop.states.last().velocity).max() < 1e-3
    loop.run_for(0.5)
    # the arm stays where it stopped (no drift from a held velocity)
    assert np.abs(np.array(loop.states.last().position) - q0).max() < 1e-4
    loop.wait_diag('sim', 'WARN', 'command timeout')


def _jacobian(path, q):
    ctrl = DeepJacobianController(ControllerConfig(), 3, 3)
    ctrl.load(path)
    return ctrl.jacobian(q)


@pytest.mark.slow
def test_controller_killed_and_restarted_from_autosave(make_loop, tmp_path, home_weights):
    auto = str(tmp_path / 'auto.npz')
    # the simulator's command timeout is on by default (UR driver behaviour)
    loop = make_loop(controller_process=True,
                     controller=dict(autosave_path=auto, autosave_period=1.0))
    loop.send_move(duration=3.0)
    q = HOME_Q[:3] + 0.05
    j_home = _jacobian(home_weights, q)
    # an autosave after learning started: J_hat differs from the initial weights
    wait_for(lambda: len(loop.commands) > 50 and (tmp_path / 'auto.npz').exists()
             and np.abs(_jacobian(auto, q) - j_home).max() > 1e-12, 90.0, 'a learned autosave')
    loop.ctrl_proc.kill()
    j_saved = _jacobian(auto, q)
    # the simulator's command timeout stops the arm once the controller is gone
    wait_for(lambda: loop.sim._timed_out, 30.0, 'simulator command timeout')
    second = str(tmp_path / 'second.npz')
    loop.start_controller(process=True, weights_file=auto, autosave_path=second,
                          learning_enabled=False)
    probe = loop.probe
    client = probe.create_client(Trigger, '/dlc_controller/save_weights')
    assert client.wait_for_service(timeout_sec=30.0)
    n = len(loop.commands)
    wait_for(lambda: len(loop.commands) > n + 20, 60.0, 'the restarted controller stepping')
    future = client.call_async(Trigger.Request())
    wait_for(future.done, 30.0, 'save_weights')
    assert future.result().success, future.result().message
    np.testing.assert_array_equal(_jacobian(second, q), j_saved)
    assert loop.ctrl_proc.alive()
    loop.assert_commands_safe()


def test_recorder_sigkilled_mid_run(make_loop, tmp_path):
    path = tmp_path / 'run.mcap'
    loop = make_loop()
    rec = NodeProcess('dlc_ros.recording.recorder_node', env=ENV, args=[
        '--output', str(path), '--flush-period', '0.2', '--topics', '/joint_states',
        '/forward_velocity_controller/commands', '/dlc_controller/tracking_error'],
        log_path=str(tmp_path / 'recorder.log'))
    try:
        loop.send_move(duration=2.0)
        loop.tracking()
        wait_for(lambda: path.exists() and path.stat().st_size > 20000, 60.0,
                 'a few flushed chunks')
        rec.kill()
        assert rec.proc.returncode == -signal.SIGKILL
    finally:
        rec.stop()
    recording = read_recording(path)
    assert not recording.complete and recording.recovered > 0
    counts = recording.counts()
    assert counts.get('/joint_states', 0) > 10, counts
    # every recovered joint state decodes, and none is missing in between
    from rclpy.serialization import deserialize_message
    stamps = [stamp_sec(deserialize_message(m.data, JointState))
              for m in recording.messages if m.topic == '/joint_states']
    steps = np.round(np.diff(stamps) / PERIOD)
    assert np.all(steps == 1), steps
    loop.assert_commands_safe()
