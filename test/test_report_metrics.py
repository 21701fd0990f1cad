"""Pure metric functions of the report (dlc_ros.report.metrics)."""

import numpy as np
import pytest

from dlc_ros.report import metrics


def test_lap_windows_from_start_period_and_count():
    assert metrics.lap_windows(0.0, 10.0, 2.0, 3.0, 2) == [(2.0, 5.0), (5.0, 8.0)]
    # Without a count: every lap that starts before the last sample.
    assert metrics.lap_windows(0.0, 10.0, 2.0, 3.0) == [(2.0, 5.0), (5.0, 8.0), (8.0, 11.0)]
    # Without timing the whole run is one lap.
    (start, end), = metrics.lap_windows(1.0, 4.0)
    assert start == 1.0 and end > 4.0
    with pytest.raises(ValueError, match='period'):
        metrics.lap_windows(0.0, 1.0, 0.0, 0.0)


def test_error_stats_by_hand():
    dx = np.array([[0.0005, 0.0, 0.0], [0.0, 0.0015, 0.0], [0.0, 0.0, -0.003],
                   [0.0003, -0.0004, 0.0]])
    st = metrics.error_stats(dx, bound=0.001)
    norms = np.array([0.0005, 0.0015, 0.003, 0.0005])
    assert st['samples'] == 4
    assert st['rms_norm'] == pytest.approx(np.sqrt(np.mean(norms ** 2)))
    assert st['max_norm'] == pytest.approx(0.003)
    assert st['max_abs_axis'] == pytest.approx([0.0005, 0.0015, 0.003])
    assert st['rms_axis'][2] == pytest.approx(0.003 / 2.0)
    assert st['frac_within_b'] == pytest.approx(0.5)    # rows 0 and 3
    assert st['frac_within_2b'] == pytest.approx(0.75)  # row 2 (3 mm) is outside 2 mm
    assert st['frac_within_1_1b'] == pytest.approx(0.5)  # 1.5 mm > 1.1 mm
    near = metrics.error_stats(np.array([[0.00105, 0.0, 0.0]]), bound=0.001)
    assert near['frac_within_1_1b'] == 1.0 and near['frac_within_b'] == 0.0
    assert metrics.error_stats(np.zeros((0, 3)), 0.001)['rms_norm'] is None


def test_module_stats_and_flags():
    e = np.array([[3.0, 4.0, 0.0], [0.0, 0.0, 0.0]])
    st = metrics.module_stats(e)
    assert st['rms_norm'] == pytest.approx(np.sqrt(12.5))
    assert st['rms_axis'] == pytest.approx([np.sqrt(4.5), np.sqrt(8.0), 0.0])
    assert metrics.flag_count([0.0, 1.0, 1.0, 0.0]) == 2
    labels = ['weight_norm_0', 'kp', 'damped', 'velocity_scaled', 'command_clamped']
    assert metrics.flag_labels(labels) == ['command_clamped', 'damped', 'velocity_scaled']


def test_compute_metrics_splits_laps():
    t = np.arange(10) * 1.0
    dx = np.zeros((10, 3))
    dx[5:, 0] = 0.002
    flags = {'damped': (t, (t >= 8).astype(float))}
    est = {1: (t, np.ones((10, 3)))}
    out = metrics.compute_metrics((t, dx), est, flags, [(0.0, 5.0), (5.0, 10.0)], 0.001)
    lap1, lap2 = out['laps']
    assert lap1['tracking']['max_norm'] == 0.0 and lap1['tracking']['frac_within_b'] == 1.0
    assert lap2['tracking']['rms_norm'] == pytest.approx(0.002)
    assert lap2['tracking']['frac_within_b'] == 0.0 and lap2['tracking']['frac_within_2b'] == 1.0
    assert (lap1['saturation']['damped'], lap2['saturation']['damped']) == (0, 2)
    assert lap2['estimated']['l1']['rms_norm'] == pytest.approx(np.sqrt(3.0))
    assert out['overall']['tracking']['samples'] == 10


def test_command_stats_detect_a_relay():
    # a smooth command (0.5 Hz, 0.2 rad/s) at 500 Hz, then the same plus eq16a's relay
    # k_s J^+ sgn(dx) flipping on most steps (a 0.03 rad/s square wave on joint 0)
    t = np.arange(5000) * 0.002
    smooth = np.stack([0.2 * np.sin(np.pi * t), 0.1 * np.cos(np.pi * t), 0 * t], axis=1)
    st = metrics.command_stats(smooth)
    # the smooth command changes by about 0.2 pi * 2 ms = 1.3 mrad/s per step at most
    assert st['samples'] == 5000 and st['max_change'] < 0.002 and st['rms_change'] < 0.0015
    assert st['sign_flip_fraction'] < 0.01
    rng = np.random.default_rng(0)
    relay = smooth.copy()
    relay[:, 0] += 0.03 * np.sign(rng.uniform(-0.3, 1.0, len(t)))
    rt = metrics.command_stats(relay)
    assert rt['max_change'] == pytest.approx(0.06, abs=0.002)
    assert rt['rms_change'] > 10 * st['rms_change'] and rt['sign_flip_fraction'] > 0.15
    assert rt['rms_change_joint'][0] > 10 * rt['rms_change_joint'][2]
    assert metrics.command_stats(np.zeros((1, 6)))['rms_change'] is None
    assert metrics.command_stats(np.zeros((0, 6)))['samples'] == 0


def test_window_metrics_split_commands_by_lap():
    t = np.arange(10) * 1.0
    cmd = np.zeros((10, 2))
    cmd[6:, 1] = [0.1, -0.1, 0.1, -0.1]
    out = metrics.compute_metrics((t, np.zeros((10, 3))), {}, {}, [(0.0, 5.0), (5.0, 10.0)],
                                  0.001, commands=(t, cmd))
    lap1, lap2 = out['laps']
    assert lap1['command']['max_change'] == 0.0
    assert lap2['command']['max_change'] == pytest.approx(0.2)
    assert lap2['command']['sign_flip_fraction'] == 1.0
    assert 'command' not in metrics.compute_metrics((t, np.zeros((10, 3))), {}, {},
                                                    [(0.0, 10.0)], 0.001)['laps'][0]
