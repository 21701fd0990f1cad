"""
Parameters of the ``sim`` node: one table, declared and validated from it.

Plain Python (no rclpy) so the table can be read by tools and tests; the node
turns each :class:`SimParam` into a ROS parameter with a descriptor and a
range.  :func:`check` returns the reason a value is refused (or None).
"""

from collections import namedtuple
import math

from dlc_ros import robots
from sim_bridge import sensor_model
from sim_bridge.sim_core import check_positions

#: name, default, description (with units), min, max, read_only, choices
SimParam = namedtuple('SimParam', 'name default description min max read_only choices')

MODES = ('realtime', 'lockstep')

SIM_PARAMS = (
    SimParam('robot', robots.DEFAULT_ROBOT,
             'the simulated arm: a robot description of dlc_ros.robots (sets the joint '
             'names, sizes, limits and the MJCF model)',
             None, None, True, robots.ROBOTS),
    SimParam('mode', 'realtime',
             "'realtime': paced to the wall clock at publish_rate; 'lockstep': advance "
             'one period per received command (or after lockstep_timeout)',
             None, None, True, MODES),
    SimParam('publish_rate', 500.0,
             'state publish and control rate (Hz); one control period per publish',
             10.0, 2000.0, True, None),
    SimParam('physics_timestep', 0.001,
             'requested MuJoCo time step (s); the control period is split into '
             'round(period / physics_timestep) equal substeps (servo gains are '
             'stable up to 1 ms)',
             0.0001, 0.001, True, None),
    # Default None: the robot's home pose (resolved by default_value).
    SimParam('initial_positions', None,
             "joint positions at start and on ~/reset (rad, one per joint in the arm's "
             "order; default the robot's home pose)",
             None, None, False, None),
    SimParam('lockstep_timeout', 0.5,
             'lockstep: advance with the held command when no command arrived for '
             'this long after a publish (s, wall clock)',
             0.001, 60.0, False, None),
    SimParam('lockstep_wait_for_first_command', True,
             'lockstep: before the first command, re-publish the initial state on '
             'timeout instead of advancing (so start-up order does not matter)',
             None, None, False, None),
    SimParam('command_timeout_enabled', True,
             'zero the velocity command when no valid command arrived for '
             'command_timeout, as the UR driver stops the arm when commands stop '
             '(off: hold the last command forever, as a bare forward_velocity_controller '
             'does)',
             None, None, False, None),
    SimParam('command_timeout', 0.1,
             'see command_timeout_enabled (s, simulated time)', 0.001, 60.0, False, None),
    SimParam('pose_noise_std', 0.0,
             'std of Gaussian noise on the published tool0 position (m)',
             0.0, 0.1, False, None),
    SimParam('pose_delay_steps', 0,
             'fault injection: the published pose is this many control periods old but '
             'stamped as fresh (an invisible delay)', 0, 1000, False, None),
    SimParam('pose_rate', 0.0,
             'pose sensor rate (Hz, <= publish_rate; 0 = one pose per control period): '
             'the pose is sampled at the first period at or after each 1 / pose_rate',
             0.0, 2000.0, False, None),
    SimParam('pose_latency', 0.0,
             'pose sensor latency (s, rounded to control periods): a pose is stamped with '
             'its measurement time and published this much later',
             0.0, 1.0, False, None),
    SimParam('tool_offset', [0.0, 0.0, 0.0],
             'tool tip [x, y, z] (m) in the tool0 frame: the measured pose and '
             '/sim/jacobian are those of the tip (changeable at run time: grasping a tool)',
             None, None, False, None),
    SimParam('joint_noise_std', 0.0,
             'std of Gaussian noise on the published joint positions (rad)',
             0.0, 0.1, False, None),
    SimParam('pose_drop_probability', 0.0,
             'probability that a tool0 pose message is not published (message loss)',
             0.0, 1.0, False, None),
    SimParam('seed', 0, 'seed of pose noise and message loss', 0, 2 ** 31 - 1, True, None),
    SimParam('publish_jacobian', True,
             'publish the ground-truth 3 x n position Jacobian on /sim/jacobian',
             None, None, False, None),
    SimParam('joint_state_last', True,
             'publish /joint_states after the pose and /sim/jacobian of the same step, so a '
             'controller stepping on the joint state has them already (false: joint state '
             'first; docs/realtime.md)', None, None, True, None),
    SimParam('diagnostics_period', 0.5, 'period of /diagnostics (s, wall clock)',
             0.05, 10.0, False, None),
    SimParam('marker_rate', 30.0,
             'rate of /sim/markers (Hz of simulated time; 0 = off): arm links from forward '
             'kinematics, tool trail, true-Jacobian ellipsoid', 0.0, 100.0, True, None),
    SimParam('marker_trail_length', 150,
             'tool positions in the trail of /sim/markers (one per marker publication)',
             1, 10000, True, None),
)

SPEC_BY_NAME = {p.name: p for p in SIM_PARAMS}


def default_value(spec, robot):
    """Return the default of ``spec`` for the arm named ``robot``."""
    if spec.name == 'initial_positions':
        return [float(v) for v in robots.get(robot).home]
    return spec.default


def check(name, value, robot=None):
    """
    Return why ``value`` is not acceptable for parameter ``name``, or None.

    ``robot``: the arm the positions are for (default: the default robot).
    """
    spec = SPEC_BY_NAME.get(name)
    if spec is None:
        return None
    if spec.choices is not None and value not in spec.choices:
        return f'{name} must be one of {", ".join(spec.choices)}, got {value!r}'
    if name == 'initial_positions':
        try:
            check_positions(list(value), robot or robots.DEFAULT_ROBOT)
        except (TypeError, ValueError) as exc:
            return str(exc)
        return None
    if name == 'tool_offset':
        return sensor_model.check_settings(dict(sensor_model.DEFAULTS, tool_offset=list(value)),
                                           1.0)
    if isinstance(value, float) and not math.isfinite(value):
        return f'{name} must be finite, got {value}'
    if spec.min is not None and not (spec.min <= value <= spec.max):
        return f'{name} = {value} outside [{spec.min}, {spec.max}]'
    return None


def sensor_settings(values):
    """Return the sensor_model settings (dict) among the parameter ``values``."""
    return {k: (list(values[k]) if k == 'tool_offset' else values[k])
            for k in sensor_model.DEFAULTS}
