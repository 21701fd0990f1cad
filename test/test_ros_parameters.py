"""Parameter declaration from the core's PARAMETER_SPECS and run-time vetting."""

import math

import pytest
from rcl_interfaces.msg import ParameterType
from rclpy.parameter import Parameter

from dlc_ros.core.config import PARAMETER_SPECS
from dlc_ros.ros import controller_params as cp
from dlc_ros.ros.parameters import descriptor, ros_default
from dlc_ros.ros.parameters import vetting_callback


def test_descriptors_follow_the_specs():
    for spec in cp.ALL_SPECS:
        d = descriptor(spec)
        assert d.description == spec.description and d.read_only == bool(spec.read_only)
        if d.type == ParameterType.PARAMETER_DOUBLE and spec.min is not None:
            r = d.floating_point_range[0]
            assert (r.from_value, r.to_value) == (spec.min, spec.max)
        if d.type == ParameterType.PARAMETER_INTEGER and spec.min is not None:
            assert d.integer_range[0].from_value == spec.min
        if spec.choices:
            assert all(c in d.additional_constraints for c in spec.choices)
    by_name = {s.name: descriptor(s) for s in cp.ALL_SPECS}
    assert by_name['hidden_sizes'].type == ParameterType.PARAMETER_INTEGER_ARRAY
    assert by_name['hidden_sizes'].read_only and by_name['controlled_joints'].read_only
    assert not by_name['eta'].read_only
    assert ros_default(PARAMETER_SPECS[1]) == [24, 24, 24]


def test_check_change_names_the_rule():
    current = {s.name: s.default for s in cp.ALL_SPECS}
    assert cp.check_change(current, {'eta': 0.05}) == ''
    assert 'region_bound' in cp.check_change(current, {'sat_width': 0.002})
    assert 'dt_max' in cp.check_change(current, {'dt_min': 0.2})
    assert 'one of' in cp.check_change(current, {'variant': 'x'})
    bad = dict(current, controlled_joints=('elbow_joint', 'gripper'))
    assert 'gripper' in cp.check_node_values(bad)


def test_vetting_callback_refuses_with_reason():
    cb = vetting_callback(lambda ch: 'no' if ch.get('a', 0) > 1 else '')
    assert cb([Parameter('a', value=0)]).successful
    res = cb([Parameter('a', value=5)])
    assert not res.successful and res.reason == 'no'
    boom = vetting_callback(lambda ch: 1 / 0)
    assert 'ZeroDivisionError' in boom([Parameter('a', value=0)]).reason


@pytest.mark.parametrize('name', ['region.yaml', 'tracking.yaml'])
def test_config_files_validate(name):
    import yaml
    with open(f'config/{name}') as f:
        values = yaml.safe_load(f)['dlc_controller']['ros__parameters']
    assert set(values) == {s.name for s in cp.ALL_SPECS}
    cfg = cp.config_from_values(values)
    assert cp.check_node_values(values) == ''
    assert cfg.hidden_sizes == (24, 24, 24) and cfg.eta == 0.01 and cfg.ks == 0.001
    if name == 'tracking.yaml':
        assert cfg.variant == 'tracking' and cfg.kp_initial == cfg.kp_final == 10.0
    else:
        assert (cfg.kp_initial, cfg.kp_final, cfg.kp_ramp_duration) == (0.01, 10.0, 20.0)
        assert math.isclose(cfg.region_bound, 0.001)


def test_max_joint_velocity_is_bounded_by_the_robot_description():
    values = {s.name: s.default for s in cp.ALL_SPECS}
    assert cp.check_node_values(values) == ''
    values['max_joint_velocity'] = 3.2  # just above the UR5e's pi rad/s
    reason = cp.check_node_values(values)
    assert 'exceeds the joint speed limit 3.142 rad/s of the ur5e' in reason, reason
    assert cp.check_change(values, {'max_joint_velocity': math.pi}) == ''
