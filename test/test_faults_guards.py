"""
Divergence guard, parameter and file inputs (docs/faults.md, rows G1-G5).

Weights or command beyond the configured bound stop the controller (zeros,
ERROR, last good weights kept and saved for inspection); out-of-range gains
and bad weights files are refused with a reason, the node keeping its state;
an unreadable MCAP makes report and replay exit non-zero with one clear line.
"""

import os
import subprocess
import sys

from harness import wait_for
import numpy as np
import pytest
from rclpy.parameter import Parameter
from recording_support import ENV
from std_srvs.srv import Trigger

from dlc_ros.core.config import ControllerConfig
from dlc_ros.core.controller import DeepJacobianController

pytestmark = pytest.mark.ros
pytest_plugins = ('faults_support',)  # fixtures make_loop, home_weights


def _call(loop, name):
    client = loop.probe.create_client(Trigger, f'/dlc_controller/{name}')
    assert client.wait_for_service(timeout_sec=10.0)
    future = client.call_async(Trigger.Request())
    wait_for(future.done, 30.0, name)
    return future.result()


def test_weight_divergence_stops_and_keeps_last_good_weights(make_loop, tmp_path):
    """
    A huge learning rate drives the weights past weight_norm_limit.

    Explicit Euler is selected: its leakage factor 1 - eta alpha beta |e| turns
    negative at eta = 1000 and the weights grow; the default bounded step
    cannot diverge this way (test_core_update_laws), but the guard must still
    stop any step that does.
    """
    path = str(tmp_path / 'inspect.npz')
    loop = make_loop(controller=dict(autosave_path=path, weight_step='euler'))
    loop.send_move(offset=(0.0, 0.0, 0.02), duration=1.0)
    loop.tracking()
    ctrl = loop.ctrl
    limit = 1.05 * float(np.max(ctrl.core.network.weight_norms()))
    assert ctrl.set_parameters([Parameter('weight_norm_limit', value=limit),
                                Parameter('eta', value=1000.0)])[0].successful
    wait_for(lambda: ctrl.board.status[0] == 'ERROR', 30.0, 'the divergence guard')
    assert 'weight_norm_limit' in ctrl.board.status[1]
    loop.wait_diag('dlc_controller', 'ERROR', 'weight_norm_limit')
    steps = ctrl.board.counter('steps')
    wait_for(lambda: ctrl.board.counter('failed_steps') > 5, 30.0, 'latched')
    assert ctrl.board.counter('steps') == steps
    np.testing.assert_array_equal(loop.last_command(), np.zeros(6))
    kept = [w.copy() for w in ctrl.core.network.arrays()]
    assert np.all(ctrl.core.network.weight_norms() <= limit)  # last good, not the diverged
    assert _call(loop, 'save_weights').success
    saved = DeepJacobianController(ControllerConfig(), 3, 3)
    saved.load(path)
    for a, b in zip(kept, saved.network.arrays()):
        np.testing.assert_array_equal(a, b)
    loop.assert_commands_safe()


def test_command_norm_guard_stops(make_loop):
    loop = make_loop()
    loop.send_move(duration=1.0)
    loop.tracking()
    ctrl = loop.ctrl
    assert ctrl.set_parameters([Parameter('command_norm_limit', value=1e-6)])[0].successful
    wait_for(lambda: 'command_norm_limit' in ctrl.board.status[1], 30.0, 'the command guard')
    loop.wait_diag('dlc_controller', 'ERROR', 'command_norm_limit')
    np.testing.assert_array_equal(loop.last_command(), np.zeros(6))
    loop.assert_commands_safe()


def test_out_of_range_gains_refused_while_running(make_loop):
    loop = make_loop()
    loop.send_move(duration=1.0)
    loop.tracking()
    ctrl = loop.ctrl
    before = ctrl.core.config
    for name, value in (('eta', -1.0), ('kp_final', 1e9), ('region_bound', 0.0),
                        ('max_joint_velocity', float('nan')), ('sat_width', 5.0),
                        ('max_joint_velocity', 6.4)):
        res = ctrl.set_parameters([Parameter(name, value=value)])[0]
        assert not res.successful and res.reason, name
        print(f'{name} = {value}: {res.reason}')
    # beyond the arm: the UR5e's pi rad/s from the robot description (issue 13)
    assert 'joint speed limit 3.142 rad/s' in res.reason, res.reason
    assert ctrl.core.config == before
    steps = ctrl.board.counter('steps')
    wait_for(lambda: ctrl.board.counter('steps') > steps + 10, 30.0, 'still stepping')
    loop.assert_commands_safe()


def _bad_files(tmp_path):
    corrupt = tmp_path / 'corrupt.npz'
    corrupt.write_bytes(b'PK\x03\x04 not really a zip')
    small = tmp_path / 'small.npz'
    DeepJacobianController(ControllerConfig(hidden_sizes=(8, 8)), 3, 3).save(str(small))
    other = tmp_path / 'other_joints.npz'
    DeepJacobianController(ControllerConfig(), 2, 3).save(str(other))
    return {'corrupt': corrupt, 'mismatched layers': small, 'mismatched joints': other,
            'missing': tmp_path / 'missing.npz'}


def test_bad_weights_files_refused_weights_kept(make_loop, tmp_path):
    loop = make_loop()
    loop.send_move(duration=1.0)
    loop.tracking()
    ctrl = loop.ctrl
    for kind, path in _bad_files(tmp_path).items():
        with ctrl._lock:
            before = [w.copy() for w in ctrl.core.network.arrays()]
        assert ctrl.set_parameters([Parameter('weights_file', value=str(path))])[0].successful
        res = _call(loop, 'load_weights')
        assert not res.success and 'cannot load' in res.message, (kind, res.message)
        print(f'{kind}: {res.message}')
        with ctrl._lock:  # refused: nothing changed but what learning did meanwhile
            assert all(a.shape == b.shape for a, b in zip(before, ctrl.core.network.arrays()))
    steps = ctrl.board.counter('steps')
    wait_for(lambda: ctrl.board.counter('steps') > steps + 10, 30.0, 'still stepping')
    loop.assert_commands_safe()


def test_bad_weights_file_at_start_is_a_clear_error(tmp_path):
    path = _bad_files(tmp_path)['mismatched layers']
    proc = subprocess.run([sys.executable, '-m', 'dlc_ros.nodes.controller_node', '--ros-args',
                           '-p', f'weights_file:={path}'], capture_output=True, text=True,
                          timeout=60, env={**os.environ, **ENV})
    assert proc.returncode != 0
    assert 'Traceback' not in proc.stderr and str(path) in proc.stderr, proc.stderr


@pytest.mark.parametrize('module', ['dlc_ros.report.cli', 'dlc_ros.recording.replay_node'])
def test_unreadable_mcap_is_a_clear_error(tmp_path, module):
    garbage = tmp_path / 'garbage.mcap'
    garbage.write_bytes(b'\x89MCAP0\r\n' + os.urandom(64))
    for path in (garbage, tmp_path / 'missing.mcap', tmp_path):
        args = [str(path), '--out', str(tmp_path / 'out')] if 'report' in module else \
            [str(path)]
        proc = subprocess.run([sys.executable, '-m', module, *args], capture_output=True,
                              text=True, timeout=60, env={**os.environ, **ENV})
        assert proc.returncode != 0, (path, proc.stderr)
        assert 'Traceback' not in proc.stderr, proc.stderr
        assert proc.stderr.strip(), 'no message'
        print(module, path.name, '->', proc.stderr.strip().splitlines()[-1])
