"""ControllerConfig / PARAMETER_SPECS: defaults, ranges and cross-checks."""

import dataclasses

import pytest

from dlc_ros.core.config import ConfigError, ControllerConfig, PARAMETER_SPECS


def test_specs_cover_every_field_with_matching_defaults():
    fields = {f.name: f.default for f in dataclasses.fields(ControllerConfig)}
    assert [s.name for s in PARAMETER_SPECS] == list(fields)
    for s in PARAMETER_SPECS:
        assert s.default == fields[s.name], s.name
        assert s.description
        assert s.type in ('double', 'integer', 'bool', 'string', 'integer_array')
        if s.type in ('double', 'integer', 'integer_array'):
            assert s.min is not None and s.max is not None and s.min <= s.max
    ControllerConfig().validate()
    ControllerConfig.tracking().validate()


def test_paper_defaults():
    c = ControllerConfig()
    assert (c.variant, c.hidden_sizes, c.activation, c.eta) == ('region', (24, 24, 24),
                                                                'sigmoid', 0.01)
    assert (c.kp_initial, c.kp_final, c.ks, c.ksl, c.region_bound, c.region_exponent) == \
        (0.01, 10.0, 0.001, 0.001, 0.001, 2)
    t = ControllerConfig.tracking()
    assert t.variant == 'tracking' and t.kp_initial == t.kp_final == 10.0


@pytest.mark.parametrize('changes, match', [
    (dict(eta=-1.0), r'eta = -1.0 is out of range \[0.0, 1000.0\]'),
    (dict(variant='fuzzy'), "variant = 'fuzzy' is not one of"),
    (dict(region_exponent=1), 'region_exponent = 1 is out of range'),
    (dict(region_exponent=2.5), 'region_exponent = 2.5 must be an integer'),
    (dict(hidden_sizes=(24, 0)), 'hidden_sizes = 0 is out of range'),
    (dict(hidden_sizes=()), 'at least one hidden layer'),
    (dict(sat_width=0.002), 'sat_width = 0.002 must be <= region_bound = 0.001'),
    (dict(observer_sat_width=0.01), 'observer_sat_width = 0.01 must be <= observer_bound'),
    (dict(kp_initial=0.0), 'kp_initial = 0.0 is out of range'),
    (dict(max_joint_velocity=float('nan')), 'max_joint_velocity = nan is out of range'),
    (dict(learning_enabled=1), 'learning_enabled = 1 must be true or false'),
    (dict(eta_mode='per_hour'), "eta_mode = 'per_hour' is not one of"),
])
def test_invalid_values_are_refused_with_name_value_and_range(changes, match):
    with pytest.raises(ConfigError, match=match):
        ControllerConfig().replace(**changes)


def test_from_dict_refuses_unknown_names():
    with pytest.raises(ConfigError, match='unknown parameter'):
        ControllerConfig.from_dict({'kp': 3.0})
    assert ControllerConfig.from_dict({'hidden_sizes': [8, 8]}).hidden_sizes == (8, 8)
