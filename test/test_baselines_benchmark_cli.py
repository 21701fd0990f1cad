"""The benchmark's figures: metric windows, table rendering, command line."""

import numpy as np
import pytest

from dlc_ros.bench.metrics import timing_figures, tracking_metrics
from dlc_ros.bench.table import tracking_table
from dlc_ros.tools import benchmark


def test_tracking_metrics_use_the_last_lap_and_first_reach():
    t = np.arange(0.0, 13.0, 0.5)                 # approach 3 s, 2 laps of 5 s
    norm = np.where(t < 4.0, 0.01, 0.001)
    norm[t >= 8.0] = 0.0005
    norm[t == 10.0] = 0.003                       # one spike in the last lap
    err = np.stack([norm, np.zeros_like(t), np.zeros_like(t)], axis=1)
    qdot = np.zeros((len(t), 3))
    qdot[3, 1] = -0.7
    m = tracking_metrics(t, err, qdot, np.zeros(len(t), bool), t > 12.0, 3.0, 5.0, 2)
    last = norm[(t >= 8.0) & (t <= 13.0)]
    assert m['last_lap_max_mm'] == pytest.approx(3.0)
    assert m['last_lap_rms_mm'] == pytest.approx(np.sqrt(np.mean(last ** 2)) * 1e3)
    assert m['reach_s'] == pytest.approx(1.0)     # |dx| < 2 mm first at t = 4 s
    assert m['settle_s'] == pytest.approx(7.5)    # below 2 mm for good after t = 10.5 s
    assert m['peak_joint_speed'] == pytest.approx(0.7)
    assert m['scaled_steps'] == 1 and m['damped_steps'] == 0
    first = norm[(t >= 3.0) & (t < 8.0)]
    assert m['lap_rms_mm'] == pytest.approx([np.sqrt(np.mean(first ** 2)) * 1e3,
                                             m['last_lap_rms_mm']])
    assert m['lap_max_mm'] == pytest.approx([10.0, 3.0])
    assert m['reach_1mm_s'] == pytest.approx(5.0)  # |dx| < 1 mm first at t = 8 s
    assert m['last_lap_cmd_change_rms'] is None       # no command given
    cmd = np.zeros((len(t), 3))
    cmd[t >= 8.0, 2] = 0.02 * (-1.0) ** np.arange(np.count_nonzero(t >= 8.0))   # a relay
    cmd[t < 8.0, 0] = 0.3                           # a step before the last lap: not in it
    m = tracking_metrics(t, err, qdot, np.zeros(len(t), bool), t > 12.0, 3.0, 5.0, 2,
                         command=cmd)
    assert m['last_lap_cmd_change_max'] == pytest.approx(0.04)
    assert m['last_lap_cmd_change_rms'] == pytest.approx(0.04)


def test_lap_figures_of_a_run_that_stopped_early():
    from dlc_ros.bench.metrics import lap_figures
    t = np.arange(0.0, 6.0, 0.5)                  # laps of 4 s from t = 1, stopped at 5.5
    laps = lap_figures(t, np.full(len(t), 0.002), 1.0, 4.0, 3)
    assert laps['rms_mm'][0] == pytest.approx(2.0) and laps['rms_mm'][2] is None
    assert laps['max_mm'][1] == pytest.approx(2.0)


def test_timing_figures_and_table():
    fig = timing_figures(np.full(100, 1e-4))
    assert fig['median_us'] == pytest.approx(100.0) and fig['n'] == 100
    row = dict(trajectory='circle', controller='A0', diverged=False, last_lap_rms_mm=None,
               last_lap_max_mm=1.0, reach_s=0.5, peak_joint_speed=0.3, damped_steps=0,
               scaled_steps=2, error_steps=0)
    text = tracking_table([row])
    assert 'circle / A0' in text and 'n/a' in text


def test_help_and_unknown_suite(capsys):
    with pytest.raises(SystemExit) as exc:
        benchmark.main(['--help'])
    assert exc.value.code == 0
    assert benchmark.main(['nonsense']) == 2
    assert 'unknown suite' in capsys.readouterr().err


def test_benchmark_defaults_are_the_experiment_gains():
    from dlc_ros.bench import roster
    from dlc_ros import experiment_config
    region, tracking = roster.configs()
    assert region == experiment_config.controller_config('region')
    assert tracking == experiment_config.controller_config('tracking')
    # the values come from the experiment's files, not from ControllerConfig's defaults
    from dlc_ros.core.config import ControllerConfig
    assert tracking != ControllerConfig.tracking() or region != ControllerConfig()
    changed = roster.configs({'eta': 0.02})
    assert changed[0].eta == changed[1].eta == 0.02
    assert changed[1].alpha_tracking_input == tracking.alpha_tracking_input


def test_benchmark_prints_the_gains_it_runs_with():
    from dlc_ros import experiment_config
    text = benchmark.gains_text({'beta_module_input': 0.5})
    for variant in ('tracking', 'region'):
        values = experiment_config.params(variant)
        line = text.split(f'gains {variant} (')[1].split('\n')[1]
        assert f"alpha_tracking_input={values['alpha_tracking_input']:g}" in line
        assert f"kp_initial={values['kp_initial']:g}" in line
        assert 'beta_module_input=0.5' in line
        for path in experiment_config.params_files(variant):
            assert path in text
    assert '--set beta_module_input=0.5' in text
