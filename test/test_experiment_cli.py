"""The ``experiment`` executable: arguments, plan timing, start-up checks (no long runs)."""

import argparse
import json

import pytest

from dlc_ros import experiment_config
from dlc_ros.tools import experiment
from dlc_ros.tools.children import Children, ChildError
from dlc_ros.tools.experiment_summary import table


def test_help_exits_zero(capsys):
    with pytest.raises(SystemExit) as exc:
        experiment.main(['--help'])
    assert exc.value.code == 0
    assert '--variant' in capsys.readouterr().out


def test_plan_goes_home_initial_position_laps():
    from dlc_ros.trajectory import shapes
    from dlc_ros.robots.ur5e import HOME_Q, tool0_position
    plan = experiment.make_plan(8.0, 2)
    moves = experiment.START_MOVE + experiment.MOVE
    assert plan.shape_start == pytest.approx(moves)
    assert plan.duration == pytest.approx(moves + 16.0)
    assert plan.positions[0] == pytest.approx(tool0_position(HOME_Q))
    i = int(round(experiment.START_MOVE * experiment.RATE))
    assert plan.times[i] == pytest.approx(experiment.START_MOVE)
    assert plan.positions[i] == pytest.approx(shapes.PAPER_INITIAL_POSITION)


def test_session_spec_carries_the_lap_timing(tmp_path):
    args = argparse.Namespace(out=str(tmp_path), period=8.0, laps=2, no_learning=True,
                              mode='lockstep', config=None, condition='ideal',
                              kp_ramp_start='lemniscate', robot='ur5e')
    assert experiment.build_parser().parse_args([]).kp_ramp_start == 'lemniscate'
    plan = experiment.make_plan(8.0, 2)
    spec = experiment.session_spec(args, 'region', '/w.npz', plan, 2)
    ramp = [a for a in spec['controller_ros_args'] if a.startswith('kp_ramp_start_time:=')]
    assert len(ramp) == 1 and float(ramp[0].split('=')[1]) == pytest.approx(plan.shape_start)
    args.kp_ramp_start = 'plan'
    assert 'kp_ramp_start_time:=0.000000000' in experiment.session_spec(
        args, 'region', '/w.npz', plan, 2)['controller_ros_args']
    meta = dict(a.split('=', 1) for a in spec['recorder_args']
                [spec['recorder_args'].index('--metadata') + 1:])
    assert float(meta['lap_start']) == pytest.approx(experiment.START + plan.shape_start)
    assert meta['lap_period'] == '8' and meta['laps'] == '2' and meta['variant'] == 'region'
    assert '/dlc_controller/estimated_error/l2' in spec['recorder_args']
    assert 'learning_enabled:=false' in spec['controller_ros_args']
    assert 'use_sim_time:=true' in spec['controller_ros_args']
    files = [spec['controller_ros_args'][i + 1]
             for i, a in enumerate(spec['controller_ros_args']) if a == '--params-file']
    assert files[:2] == experiment_config.params_files('region')
    assert files[1].endswith('config/experiment_region.yaml')
    assert spec['end'] == pytest.approx(experiment.START + plan.duration + experiment.TAIL)
    assert not spec['wait_for_plan']  # lockstep: the simulator waits for its subscribers
    args.mode = 'realtime'  # the simulator's clock runs from its start: plan first
    assert experiment.session_spec(args, 'region', '/w.npz', plan, 2)['wait_for_plan']


def test_bad_weights_file_is_refused_before_anything_starts(tmp_path, capsys):
    bad = tmp_path / 'bad.npz'
    bad.write_text('not weights')
    rc = experiment.main(['--weights', str(bad), '--out', str(tmp_path / 'out'),
                          '--variant', 'tracking'])
    assert rc == 1
    assert 'not a readable .npz weights file' in capsys.readouterr().err
    assert not (tmp_path / 'out' / 'tracking').exists()


def test_a_dying_child_is_named_with_its_log(tmp_path):
    children = Children(str(tmp_path))
    child = children.start('broken', 'dlc_ros.nodes.no_such_module')
    child.proc.wait(timeout=30.0)
    with pytest.raises(ChildError, match='broken exited with code 1') as exc:
        children.check()
    assert 'No module named' in str(exc.value)
    assert children.stop(['broken'])['broken'] == 1


def test_experiment_configs_differ_from_the_paper_only_in_the_learning_settings():
    from dlc_ros.resources import config_file, read_params
    # docs/gains.md: alpha, beta, the sigma floor; region also the eqB4 loop-gain limit
    # (tracking keeps the paper's 0), eqR1's limit and a larger robust term k_s (0c); tracking
    # a larger k_s with the boundary layer of eqS1/eqS2 (0f; its sgn chattered at 0.03, 0d)
    # and a limit on the error its update laws see (docs/sensing.md: a tool grasped); tracking
    # alpha 2048 with eqB6's step-length exponent (docs/gains.md top section)
    gains = {'region': (4.0, 0.1), 'tracking': (2048.0, 0.001)}
    extra = {'region': {'learning_gain_limit': 0.16, 'region_error_limit': 0.03,
                        'jacobian_sigma_floor': 0.15, 'ks': 0.01},
             'tracking': {'learning_error_limit': 0.01, 'jacobian_sigma_floor': 0.15,
                          'ks': 0.03, 'robust_layer_steps': 8.0,
                          'learning_step_exponent': 2.0}}
    for variant in ('region', 'tracking'):
        paper = read_params(config_file(f'{variant}.yaml'))
        overrides = read_params(config_file(f'experiment_{variant}.yaml'))
        ours = experiment_config.params(variant)
        diff = {k for k in paper if paper[k] != ours[k]}
        assert set(ours) == set(paper) and set(overrides) == diff  # overrides only
        gain_names = {f'{g}_{n}' for g in ('alpha', 'beta')
                      for n in ('module_input', 'module_output', 'tracking_input',
                                'tracking_output')}
        assert diff == gain_names | set(extra[variant])
        alpha, beta = gains[variant]
        assert all(ours[k] == (alpha if k.startswith('alpha') else beta) for k in gain_names)
        assert all(ours[k] == v for k, v in extra[variant].items())
        assert variant == 'region' or ours['learning_gain_limit'] == 0.0
        assert paper['learning_gain_limit'] == 0.0 and paper['region_error_limit'] == 0.0
        assert paper['jacobian_sigma_floor'] == 0.0
        assert paper['learning_step_exponent'] == 0.0 and paper['weight_rate_limit'] == 1.0


def test_summary_table_formats_rows():
    row = {'variant': 'region', 'wall_seconds': 12.0,
           'last_lap': {'rms_norm': 0.0015, 'max_norm': 0.003, 'frac_within_b': 0.5,
                        'frac_within_2b': 0.99},
           'lap_figures': [{'rms_norm': 0.004, 'max_norm': 0.009, 'frac_within_b': 0.1,
                            'frac_within_1_1b': 0.2},
                           {'rms_norm': 0.0015, 'max_norm': 0.003, 'frac_within_b': 0.5,
                            'frac_within_1_1b': 0.875}],
           'estimated_rms': {'approach': {'l1': 0.002}, 'last_lap': {'l1': 0.001}}}
    text = table([row])
    assert 'region' in text and '1.50' in text and '99.0' in text and '2.00 -> 1.00' in text
    assert 'lap 1: 4.00 / 9.00, 20.0 %' in text and 'lap 2: 1.50 / 3.00, 87.5 %' in text
    json.dumps(row)


def test_session_spec_of_the_panda_gives_sim_and_controller_its_params_file(tmp_path):
    args = argparse.Namespace(out=str(tmp_path), period=8.0, laps=1, no_learning=False,
                              mode='lockstep', config=None, condition='ideal',
                              kp_ramp_start='lemniscate', robot='panda')
    spec = experiment.session_spec(args, 'tracking', '/w.npz', experiment.make_plan(8.0, 1),
                                   2)
    robot_file = experiment.robot_params_files('panda')[0]
    assert robot_file.endswith('robot_panda.yaml')
    assert robot_file in spec['controller_ros_args'] and robot_file in spec['sim_ros_args']
    assert 'robot=panda' in spec['recorder_args']


def test_session_spec_records_the_per_step_topics_in_process_by_default(tmp_path):
    from dlc_ros.recording.tap import tapped_topics
    args = argparse.Namespace(out=str(tmp_path), period=8.0, laps=1, no_learning=False,
                              mode='lockstep', config=None, condition='ideal',
                              kp_ramp_start='lemniscate', robot='ur5e')
    plan = experiment.make_plan(8.0, 1)
    assert experiment.build_parser().parse_args([]).recording == 'tap'
    # a caller without the option (soak watches its MCAP grow) records over DDS
    dds = experiment.session_spec(args, 'tracking', '/w.npz', plan, 2)
    assert '--tapped' not in dds['recorder_args'] and not dds['tap_files']
    assert not any(a.startswith('record_tap:=') for a in dds['controller_ros_args'])
    args.recording = 'tap'
    spec = experiment.session_spec(args, 'tracking', '/w.npz', plan, 2)
    run_dir = tmp_path / 'tracking'
    ctrl, sim = str(run_dir / 'controller.tap'), str(run_dir / 'sim.tap')
    assert f'record_tap:={ctrl}' in spec['controller_ros_args']
    assert f'record_tap:={sim}' in spec['sim_ros_args']
    rec = spec['recorder_args']
    assert rec[rec.index('--merge') + 1:rec.index('--merge') + 3] == [ctrl, sim]
    tapped = rec[rec.index('--tapped') + 1:rec.index('--merge')]
    assert tapped == tapped_topics() == spec['tapped']
    assert sorted(spec['tap_files']) == sorted([ctrl, sim])
