"""Every shipped config/*.yaml is valid against the parameter specs of its node."""

import pathlib

import pytest
import yaml

from dlc_ros import experiment_config
from dlc_ros.core.config import ConfigError
from dlc_ros.nodes.trajectory_node import SPECS as TRAJECTORY_SPECS
from dlc_ros.ros import controller_params as cp
from sim_bridge import sim_params

CONFIG = pathlib.Path(__file__).resolve().parents[1] / 'config'
FILES = sorted(CONFIG.glob('*.yaml'))
#: Node name in a params file -> its parameter specs.
SPECS = {'dlc_controller': cp.ALL_SPECS, 'sim': sim_params.SIM_PARAMS,
         'dlc_trajectory': TRAJECTORY_SPECS}


def _sections(path):
    data = yaml.safe_load(path.read_text())
    assert isinstance(data, dict) and data, f'{path.name}: no node section'
    for node, section in data.items():
        assert node in SPECS, f'{path.name}: unknown node {node!r}'
        yield node, section['ros__parameters']


@pytest.mark.parametrize('path', FILES, ids=lambda p: p.name)
def test_every_value_fits_its_spec(path):
    for node, values in _sections(path):
        specs = {s.name: s for s in SPECS[node]}
        unknown = sorted(set(values) - set(specs) - {'use_sim_time'})
        assert not unknown, f'{path.name} [{node}]: unknown parameters {unknown}'
        for name, value in values.items():
            if name in specs:
                assert not specs[name].problem(value), specs[name].problem(value)
        if node == 'sim':
            for name, value in values.items():
                assert not sim_params.check(name, value, values.get('robot')), name


@pytest.mark.parametrize('path', FILES, ids=lambda p: p.name)
def test_controller_sections_make_a_valid_node_with_the_defaults(path):
    for node, values in _sections(path):
        if node != 'dlc_controller':
            continue
        merged = {s.name: s.default for s in cp.ALL_SPECS}
        merged.update(values)
        cp.config_from_values(merged)  # ConfigError on a cross-parameter rule
        assert cp.check_node_values(merged) == ''


def test_experiment_settings_are_the_paper_file_plus_the_overrides():
    for variant in experiment_config.VARIANTS:
        experiment_config.controller_config(variant)  # merged, validated


def test_the_check_can_fail():
    spec = {s.name: s for s in cp.ALL_SPECS}['eta']
    assert 'out of range' in spec.problem(-1.0)
    with pytest.raises(ConfigError):
        cp.config_from_values(dict({s.name: s.default for s in cp.ALL_SPECS}, sat_width=1.0))


def test_the_high_gain_profile_changes_only_the_learning_gains_and_their_limit():
    from dlc_ros.resources import read_params
    high = read_params(CONFIG / 'experiment_high_gain.yaml')
    # docs/gains.md: alpha, beta and the eqB4 loop-gain limit this alpha needs
    assert high.pop('learning_gain_limit') == 0.16
    assert {k.split('_')[0] for k in high} == {'alpha', 'beta'} and len(high) == 8
    assert all(v == (4096.0 if k.startswith('alpha') else 0.001) for k, v in high.items())
