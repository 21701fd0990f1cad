"""
Parameters of the ``dlc_controller`` node: the core's PARAMETER_SPECS plus node settings.

The learning settings (gains, bounds, layer sizes, variant ...) come from
``dlc_ros.core.config.PARAMETER_SPECS`` unchanged; :data:`NODE_SPECS` adds the
plumbing (joints, timeouts, dt gate, weights files, rates).  A run-time change
is accepted only if ``ControllerConfig.validate()`` and the node checks pass;
otherwise it is refused with the reason and the last good set is kept.
"""

from dlc_ros import robots
from dlc_ros.contract import ParamSpec as P
from dlc_ros.core import registry
from dlc_ros.core.config import ConfigError, ControllerConfig, PARAMETER_SPECS
from dlc_ros.robots.limits import limits_of
from dlc_ros.ros.parameters import check_choices
from dlc_ros.ros.qos import DURABILITIES

#: The default arm's joints and the joints its paper experiment controls.
DEFAULT_JOINTS = robots.get().joint_names
DEFAULT_CONTROLLED = robots.get().controlled_joints

#: Values of ``controller_type`` at import: every registered controller (dlc_ros.core.registry).
CONTROLLER_TYPES = registry.names()

NODE_SPECS = (
    P('controller_type', 'string', 'deep',
      'controller hosted (dlc_ros.core.registry): '
      + '; '.join(f'{i.name} ({i.summary})' for i in registry.controllers()),
      read_only=True, choices=CONTROLLER_TYPES),
    P('robot', 'string', robots.DEFAULT_ROBOT,
      'robot description (dlc_ros.robots) whose DH table is the known structure of '
      'adaptive_jacobian (A2); the node also takes the joint speed limits (bound of '
      'max_joint_velocity, joint-jump check) and the reach bound from it; the learning '
      'controllers do not use it',
      read_only=True, choices=robots.ROBOTS),
    P('joint_names', 'string_array', DEFAULT_JOINTS,
      'all joints of the command vector, in the order of '
      '/forward_velocity_controller/commands and of /sim/jacobian\'s columns (the arm\'s '
      'order)', read_only=True),
    P('controlled_joints', 'string_array', DEFAULT_CONTROLLED,
      'joints the learned Jacobian drives (the paper: the 3 major axes); the others '
      'are commanded zero velocity', read_only=True),
    P('joint_state_timeout', 'double', 0.5,
      'watchdog: no joint state for this long (steady clock) -> zero command, WARN, s',
      1e-3, 60.0),
    P('pose_timeout', 'double', 0.5,
      'watchdog: no pose for this long (steady clock) -> zero command, WARN, s', 1e-3, 60.0),
    P('pose_max_age', 'double', 0.05,
      'largest joint-state stamp minus pose stamp accepted; older pose -> zero command, '
      'WARN, s', 0.0, 60.0),
    P('sync_pose', 'bool', True,
      'wait for the pose carrying the joint state stamp before stepping (the simulator '
      'publishes the pose first, joint_state_last); false: step at once with the latest pose'),
    P('pose_matching', 'bool', False,
      'for a pose slower and later than the joint states (camera, motion capture): step '
      'once per new pose on the joint state of its stamp, hold the command in between '
      '(dlc_ros.core.pose_matching, docs/sensing.md); sync_pose is then not used',
      read_only=True),
    P('pose_noise_std', 'double', 0.0,
      "the pose sensor's noise, standard deviation per axis, as stated by its datasheet; "
      'controllers that use it (A4 broyden and rls: an increment is learned only once '
      'it is 10x this) read it at start-up; 0 = exact sensing, m', 0.0, 0.01,
      read_only=True),
    P('dt_min', 'double', 1e-6,
      'smallest stamp difference stepped; backwards or below it -> zero command, WARN '
      '(a repeated stamp: see repeat_answer_gap), s', 1e-9, 1.0),
    P('repeat_answer_gap', 'double', 0.05,
      'a joint state repeating the last stamp is answered again (the last command '
      're-sent) only when no command went out for this long: a lockstep simulator '
      're-sends a state it got no answer for; faster repeats (bursts) are ignored, '
      'so a lockstep simulator never advances twice for one state, s', 0.001, 10.0),
    P('dt_max', 'double', 0.1,
      'largest stamp difference stepped; a longer gap -> zero command, WARN, observers '
      'reset, s', 1e-4, 10.0),
    P('weights_file', 'string', '',
      'weights file (.npz, dlc_ros.core.weights_io) loaded at start and by ~/load_weights, '
      '~/reset_learning; empty: random initialisation'),
    P('autosave_path', 'string', '',
      'file written by ~/save_weights, every autosave_period and at shutdown; empty: none'),
    P('autosave_period', 'double', 60.0, 'period of the automatic weights save, s',
      1.0, 86400.0, read_only=True),
    P('diagnostics_decimation', 'integer', 1,
      'publish desired_position, tracking_error, estimated_error/l* and learning_state '
      'every N-th step (the command every step); 1 keeps recordings complete, larger N '
      'saves CPU per step (docs/realtime.md)', 1, 1000),
    P('record_tap', 'string', '',
      'spool file where the node itself records its per-step outputs (command, '
      'desired_position, tracking_error, estimated_error/l*, learning_state*), for a '
      'recorder run with --tapped/--merge; empty: off (dlc_ros.recording.tap, '
      'docs/realtime.md)', read_only=True),
    P('publish_diagnostics_rate', 'double', 2.0, 'rate of /diagnostics, Hz', 0.1, 100.0,
      read_only=True),
    P('watchdog_rate', 'double', 20.0, 'rate of the stale-input watchdog, Hz', 1.0, 1000.0,
      read_only=True),
    P('hardware_id', 'string', 'ur5e', 'hardware_id of the /diagnostics entry',
      read_only=True),
    P('position_jump_tolerance', 'double', 0.01,
      'a controlled joint moving more than its speed limit x dt plus this between two '
      'joint states (robot reset or moved) drops the trajectory: zero command, WARN, rad',
      1e-4, 1.0),
    P('check_reach', 'bool', True,
      'refuse trajectories with a point beyond the arm\'s reach (a sphere around the '
      'shoulder derived from the robot description); false only for fault injection'),
    P('max_trajectory_speed', 'double', 1.0,
      'largest Cartesian speed a trajectory may imply (interpolated, including the move '
      'from the current desired position), m/s; UR5e data sheet: typical TCP speed 1 m/s',
      1e-3, 10.0),
    P('max_trajectory_acceleration', 'double', 5.0,
      'largest Cartesian acceleration a trajectory may imply (interpolated), m/s^2 (the '
      'paper\'s lemniscate: 0.085 at T = 20 s, 2.1 at T = 4 s)', 1e-3, 1000.0),
    P('max_start_delay', 'double', 30.0,
      'a non-zero header.stamp at most this far ahead of the latest joint-state stamp '
      '(the controller\'s clock) is accepted, s', 0.0, 1e6),
    P('max_start_age', 'double', 1.0,
      'a non-zero header.stamp at most this far behind the latest joint-state stamp is '
      'accepted (it then starts part-way), s', 0.0, 1e6),
    P('trajectory_durability', 'string', 'volatile',
      'durability of the /dlc_controller/trajectory subscription (RELIABLE, depth 10): '
      'volatile (ros2_controllers convention, every publisher matches) or transient_local '
      '(also receives the last message of a latched publisher started earlier; a volatile '
      'publisher then does not match)', read_only=True, choices=DURABILITIES),
)

ALL_SPECS = tuple(PARAMETER_SPECS) + NODE_SPECS
CORE_NAMES = tuple(s.name for s in PARAMETER_SPECS)


def config_from_values(values):
    """Return a validated ControllerConfig from {name: value} (core names only used)."""
    return ControllerConfig.from_dict({n: values[n] for n in CORE_NAMES if n in values})


def check_node_values(values):
    """Return a reason if the node settings in ``values`` are inconsistent, else ''."""
    kind = values['controller_type']
    if kind not in registry.names():   # the live registry: a controller registered later
        return f'controller_type={kind!r} is not one of {list(registry.names())}'
    chosen = ('robot', 'trajectory_durability')
    reason = check_choices(NODE_SPECS, {k: values[k] for k in chosen})
    if reason:
        return reason
    joints, controlled = list(values['joint_names']), list(values['controlled_joints'])
    if len(set(joints)) != len(joints):
        return f'joint_names {joints} contains duplicates'
    if not controlled or len(set(controlled)) != len(controlled):
        return f'controlled_joints {controlled} must be non-empty and unique'
    extra = [j for j in controlled if j not in joints]
    if extra:
        return f'controlled_joints {extra} are not in joint_names {joints}'
    if not values['dt_min'] < values['dt_max']:
        return f'dt_min = {values["dt_min"]} must be < dt_max = {values["dt_max"]}'
    return speed_limit_problem(values['max_joint_velocity'], controlled, values['robot'])


def speed_limit_problem(max_joint_velocity, controlled, robot_name):
    """Return why max_joint_velocity exceeds a controlled joint's limit, or ''."""
    robot = limits_of(robot_name)
    known = [j for j in controlled if j in robot.joint_names]
    if not known:
        return ''
    limit = float(min(robot.speed_limit(known)))
    if max_joint_velocity > limit:
        return (f'max_joint_velocity = {max_joint_velocity} rad/s exceeds the joint speed '
                f'limit {limit:.4g} rad/s of the {robot.name} (robot description)')
    return ''


def check_change(current, changes):
    """
    Vet a run-time change: return '' to accept or the reason to refuse.

    ``current`` is the full {name: value} set in effect, ``changes`` the
    requested subset.  Checks choices, ControllerConfig.validate() (ranges and
    cross-parameter rules such as sat_width <= region_bound) and the node rules.
    """
    reason = check_choices(ALL_SPECS, changes)
    if reason:
        return reason
    merged = dict(current)
    merged.update(changes)
    try:
        config_from_values(merged)
    except ConfigError as exc:
        return str(exc)
    return check_node_values(merged)
