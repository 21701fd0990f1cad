"""
Parameters of the ``sim`` node: one table, declared and validated from it.

Plain Python (no rclpy) so the table can be read by tools and tests; the node
declares each :class:`dlc_ros.contract.ParamSpec` with the descriptor of
:func:`dlc_ros.ros.parameters.descriptor`.  :func:`check` returns the reason
a value is refused (or None): the spec's own check, plus the robot's joint
limits for ``initial_positions`` and the sensor model's rules.
"""

from dlc_ros import robots
from dlc_ros.contract import ParamSpec as P
from sim_bridge import sensor_model
from sim_bridge.sim_core import check_positions


MODES = ('realtime', 'lockstep')

SIM_PARAMS = (
    P('robot', 'string', robots.DEFAULT_ROBOT,
      'the simulated arm: a robot description of dlc_ros.robots (sets the joint '
      'names, sizes, limits and the MJCF model)',
      None, None, True, robots.ROBOTS),
    P('mode', 'string', 'realtime',
      "'realtime': paced to the wall clock at publish_rate; 'lockstep': advance "
      'one period per received command (or after lockstep_timeout)',
      None, None, True, MODES),
    P('publish_rate', 'double', 500.0,
      'state publish and control rate (Hz); one control period per publish',
      10.0, 2000.0, True),
    P('physics_timestep', 'double', 0.001,
      'requested MuJoCo time step (s); the control period is split into '
      'round(period / physics_timestep) equal substeps (servo gains are '
      'stable up to 1 ms)',
      0.0001, 0.001, True),
    # Default None: the robot's home pose (resolved by default_value).
    P('initial_positions', 'double_array', None,
      "joint positions at start and on ~/reset (rad, one per joint in the arm's "
      "order; default the robot's home pose)",
      None, None, False),
    P('lockstep_timeout', 'double', 0.5,
      'lockstep: advance with the held command when no command arrived for '
      'this long after a publish (s, wall clock)',
      0.001, 60.0, False),
    P('lockstep_wait_for_first_command', 'bool', True,
      'lockstep: before the first command, re-publish the initial state on '
      'timeout instead of advancing (so start-up order does not matter)',
      None, None, False),
    P('lockstep_start_subscribers', 'integer', 0,
      'lockstep: publish the initial state only once /joint_states and the pose '
      'each have this many matched subscriptions and the command topic a matched '
      'publisher, and take no command before (0: start at once); the experiment '
      'sets 2 (controller and recorder) so that no start-up race decides the first '
      'step and nothing goes unrecorded', 0, 100, True),
    P('lockstep_end_time', 'double', 0.0,
      'lockstep: stop advancing at this simulated time (s; 0: never); the state at '
      'it is the last one published, later commands are ignored, so a run has a '
      'fixed number of steps whenever it is stopped', 0.0, 1e6, True),
    P('command_timeout_enabled', 'bool', True,
      'zero the velocity command when no valid command arrived for '
      'command_timeout, as the UR driver stops the arm when commands stop '
      '(off: hold the last command forever, as a bare forward_velocity_controller '
      'does)',
      None, None, False),
    P('command_timeout', 'double', 0.1,
      'see command_timeout_enabled (s, simulated time)', 0.001, 60.0, False),
    P('pose_noise_std', 'double', 0.0,
      'std of Gaussian noise on the published tool0 position (m)',
      0.0, 0.1, False),
    P('pose_delay_steps', 'integer', 0,
      'fault injection: the published pose is this many control periods old but '
      'stamped as fresh (an invisible delay)', 0, 1000, False),
    P('pose_rate', 'double', 0.0,
      'pose sensor rate (Hz, <= publish_rate; 0 = one pose per control period): '
      'the pose is sampled at the first period at or after each 1 / pose_rate',
      0.0, 2000.0, False),
    P('pose_latency', 'double', 0.0,
      'pose sensor latency (s, rounded to control periods): a pose is stamped with '
      'its measurement time and published this much later',
      0.0, 1.0, False),
    P('tool_offset', 'double_array', [0.0, 0.0, 0.0],
      'tool tip [x, y, z] (m) in the tool0 frame: the measured pose and '
      '/sim/jacobian are those of the tip (changeable at run time: grasping a tool)',
      None, None, False),
    P('joint_noise_std', 'double', 0.0,
      'std of Gaussian noise on the published joint positions (rad)',
      0.0, 0.1, False),
    P('pose_drop_probability', 'double', 0.0,
      'probability that a tool0 pose message is not published (message loss)',
      0.0, 1.0, False),
    P('seed', 'integer', 0, 'seed of pose noise and message loss', 0, 2 ** 31 - 1, True),
    P('publish_jacobian', 'bool', True,
      'publish the ground-truth 3 x n position Jacobian on /sim/jacobian',
      None, None, False),
    P('joint_state_last', 'bool', True,
      'publish /joint_states after the pose and /sim/jacobian of the same step, so a '
      'controller stepping on the joint state has them already (false: joint state '
      'first; docs/realtime.md)', None, None, True),
    P('record_tap', 'string', '',
      'spool file where the node itself records /joint_states, the pose, /clock and '
      '/sim/jacobian, for a recorder run with --tapped/--merge; empty: off '
      '(dlc_ros.recording.tap, docs/realtime.md)', None, None, True),
    P('diagnostics_period', 'double', 0.5, 'period of /diagnostics (s, wall clock)',
      0.05, 10.0, False),
    P('marker_rate', 'double', 30.0,
      'rate of /sim/markers (Hz of simulated time; 0 = off): arm links from forward '
      'kinematics, tool trail, true-Jacobian ellipsoid', 0.0, 100.0, True),
    P('marker_trail_length', 'integer', 150,
      'tool positions in the trail of /sim/markers (one per marker publication)',
      1, 10000, True),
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
    reason = spec.problem(value)
    if reason:
        return reason
    if name == 'initial_positions':
        try:
            check_positions(list(value), robot or robots.DEFAULT_ROBOT)
        except (TypeError, ValueError) as exc:
            return str(exc)
        return None
    if name == 'tool_offset':
        return sensor_model.check_settings(dict(sensor_model.DEFAULTS, tool_offset=list(value)),
                                           1.0)
    return None


def sensor_settings(values):
    """Return the sensor_model settings (dict) among the parameter ``values``."""
    return {k: (list(values[k]) if k == 'tool_offset' else values[k])
            for k in sensor_model.DEFAULTS}
