"""
The interface contract of dlc_ros, declared once: topics, status, parameter specs.

Every topic the nodes, the recorder, the experiment and the report use is a
:class:`Topic` here: its name (the Topic *is* the name string), its message
type (``pkg/msg/Type``, resolved to a class by :mod:`dlc_ros.ros.topics`)
and the QoS class of its publishers and subscriptions (``'command'``,
``'output'`` (per-step streams: a deep publisher history), ``'sensor'``,
``'trajectory_pub'``, ``'trajectory_sub'``; the profiles are in
:mod:`dlc_ros.ros.qos`).  Plain Python: the report and the core read it
without ROS.  docs/interface.md documents the contract for users.

Status levels (:class:`Level`) are those of diagnostic_msgs/DiagnosticStatus;
they are ``str`` members, so ``Level.WARN == 'WARN'``.

Every ROS parameter of every node is a :class:`ParamSpec` (the controller's
learning settings in ``dlc_ros.core.config``, the node settings in
``dlc_ros.ros.controller_params``, the simulator's in ``sim_bridge.sim_params``,
the trajectory node's in its module); ``dlc_ros.ros.parameters`` builds the
descriptors from them and :meth:`ParamSpec.problem` is the one check of a value.
"""

import dataclasses
import enum
import math
import numbers
import re


class Topic(str):
    """
    A topic name with its message type and QoS classes.

    ``qos``: the publishers' QoS class; ``sub_qos``: the subscriptions'
    (default the same).
    """

    def __new__(cls, name, msg_type, qos, sub_qos=None):
        """Return the name string carrying type and QoS."""
        topic = super().__new__(cls, name)
        topic.msg_type = msg_type
        topic.qos = qos
        topic.sub_qos = sub_qos or qos
        return topic

    @property
    def name(self):
        """Return the plain name string."""
        return str(self)


#: Task-space dimension p: the controlled point's position (x, y, z) in ``base``.
TASK_DIM = 3

# ------------------------------------------------------------ simulator side
#: Joint states (the arm's joint order), published every control period.
JOINT_STATES = Topic('/joint_states', 'sensor_msgs/msg/JointState', 'output', 'sensor')
#: Measured tool pose in frame ``base`` (the UR driver's tcp_pose_broadcaster).
POSE = Topic('/tcp_pose_broadcaster/pose', 'geometry_msgs/msg/PoseStamped', 'output',
             'sensor')
#: Simulated time.
CLOCK = Topic('/clock', 'rosgraph_msgs/msg/Clock', 'output', 'command')
#: Ground-truth 3 x n position Jacobian, row-major (evaluation only: known_jacobian).
SIM_JACOBIAN = Topic('/sim/jacobian', 'std_msgs/msg/Float64MultiArray', 'output', 'sensor')
#: Diagnostics of every node.
DIAGNOSTICS = Topic('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray', 'command')
#: Visualisation of the arm (links from the description's FK), tool trail, true-J ellipsoid.
SIM_MARKERS = Topic('/sim/markers', 'visualization_msgs/msg/MarkerArray', 'command')

# ----------------------------------------------------------- controller side
#: Joint velocity command (n values, the arm's joint order), as ros2_control's
#: forward_velocity_controller takes it.
COMMANDS = Topic('/forward_velocity_controller/commands', 'std_msgs/msg/Float64MultiArray',
                 'output', 'command')
#: Desired tool trajectory (input of the controller).
TRAJECTORY = Topic('/dlc_controller/trajectory', 'trajectory_msgs/msg/MultiDOFJointTrajectory',
                   'trajectory_pub', 'trajectory_sub')
#: Desired position x_d at each step.
DESIRED = Topic('/dlc_controller/desired_position', 'geometry_msgs/msg/PointStamped', 'output',
                'command')
#: Tracking error x - x_d at each step.
TRACKING_ERROR = Topic('/dlc_controller/tracking_error', 'geometry_msgs/msg/Vector3Stamped',
                       'output', 'command')
#: Learning state (labelled values: weight norms, k_p, condition number ...).
LEARNING_STATE = Topic('/dlc_controller/learning_state', 'std_msgs/msg/Float64MultiArray',
                       'output', 'command')
#: The same values stamped, with named fields (JointState: name[] and position[]).
LEARNING_STATE_STAMPED = Topic('/dlc_controller/learning_state_stamped',
                               'sensor_msgs/msg/JointState', 'output', 'command')
#: Visualisation: desired path and point, learned J_hat ellipsoid.
CONTROLLER_MARKERS = Topic('/dlc_controller/markers', 'visualization_msgs/msg/MarkerArray',
                           'command')
#: Prefix of the estimated-error topics, one per network module (eq25).
ESTIMATED_ERROR_PREFIX = '/dlc_controller/estimated_error/'
ESTIMATED_ERROR_RE = re.compile(r'^/dlc_controller/estimated_error/l(\d+)$')


def estimated_error(index):
    """Return the estimated-error topic of module ``index`` (1-based)."""
    return Topic(f'{ESTIMATED_ERROR_PREFIX}l{int(index)}', 'geometry_msgs/msg/Vector3Stamped',
                 'output', 'command')


#: Topics the simulator publishes.
SIM_TOPICS = (JOINT_STATES, POSE, CLOCK, SIM_JACOBIAN, DIAGNOSTICS, SIM_MARKERS)
#: Topics the controller publishes (with the estimated errors of its modules).
CONTROLLER_TOPICS = (COMMANDS, DESIRED, TRACKING_ERROR, LEARNING_STATE, LEARNING_STATE_STAMPED,
                     CONTROLLER_MARKERS)

_FIXED = {t.name: t for t in SIM_TOPICS + CONTROLLER_TOPICS + (TRAJECTORY,)}


def contract_topics(num_modules):
    """Return every topic of the contract for a network with ``num_modules`` modules."""
    est = tuple(estimated_error(i + 1) for i in range(num_modules))
    return SIM_TOPICS + CONTROLLER_TOPICS + est + (TRAJECTORY,)


def topic(name):
    """Return the contract Topic called ``name``; KeyError if it is none."""
    if ESTIMATED_ERROR_RE.match(name):
        return estimated_error(int(ESTIMATED_ERROR_RE.match(name).group(1)))
    return _FIXED[name]


class Level(str, enum.Enum):
    """Status level of a node or a step (diagnostic_msgs/DiagnosticStatus levels)."""

    OK = 'OK'
    WARN = 'WARN'
    ERROR = 'ERROR'

    @property
    def severity(self):
        """Return 0, 1 or 2 (the DiagnosticStatus byte value)."""
        return _SEVERITY[self.value]

    def __str__(self):
        """Return the plain name ('OK', 'WARN', 'ERROR')."""
        return self.value


_SEVERITY = {'OK': 0, 'WARN': 1, 'ERROR': 2}


class Status(enum.Enum):
    """
    Why a node is in its state: a code with its level and default text.

    In the style of MoveIt Servo's ``StatusCode``: a stable name and number
    per situation, so tools can tell situations apart without parsing the
    message; the message (``text`` or a more precise reason) stays for
    humans.  The ``/diagnostics`` entry carries it as ``status_code``.
    """

    def __new__(cls, code, level, text):
        """Create a member with its number, :class:`Level` and text."""
        member = object.__new__(cls)
        member._value_ = code
        member.level = Level(level)
        member.text = text
        return member

    # controller: normal operation
    STARTING = (0, 'OK', 'starting')
    RUNNING = (1, 'OK', 'running')
    FIRST_JOINT_STATE = (2, 'OK', 'first joint state received')
    IDLE = (3, 'OK', 'idle: no trajectory received, holding position')
    PAUSED = (4, 'OK', 'paused')
    WAITING_FOR_POSE = (5, 'OK', 'waiting for the next pose')
    HOLDING_AFTER_RESET = (6, 'OK', 'holding the measured position after ~/reset')
    # controller: the step ran with a warning (damping, scaling, clamped dt ...)
    STEP_WARNING = (10, 'WARN', 'step warning')
    # controller: inputs missing or unusable -> zero velocity
    WAITING_FOR_JOINT_STATES = (20, 'WARN', 'waiting for joint states')
    NO_POSE = (21, 'WARN', 'no pose received yet')
    STALE_POSE = (22, 'WARN', 'pose older than the joint state (pose_max_age)')
    DT_TOO_SMALL = (23, 'WARN', 'dt below dt_min (stamp repeated or backwards)')
    DT_TOO_LARGE = (24, 'WARN', 'dt above dt_max: step skipped, observers reset')
    INPUT_TIMEOUT = (25, 'WARN', 'no input within its timeout (watchdog)')
    NO_SIM_JACOBIAN = (26, 'WARN', 'known_jacobian: no /sim/jacobian received yet')
    REJECTED_TRAJECTORY = (27, 'WARN', 'trajectory rejected')
    TRAJECTORY_DROPPED = (28, 'WARN', 'holding the measured position: trajectory dropped '
                                      '(clock jump, robot reset or moved, watchdog)')
    INPUT_DISCONTINUITY = (29, 'WARN', 'joint-state clock jumped backwards or a joint jumped')
    INCOMPATIBLE_QOS = (30, 'WARN', 'a publisher offers incompatible QoS')
    # controller: errors -> zero velocity
    REJECTED_JOINT_STATE = (40, 'ERROR', 'joint state rejected')
    REJECTED_POSE = (41, 'ERROR', 'pose rejected')
    REJECTED_JACOBIAN = (42, 'ERROR', '/sim/jacobian message rejected')
    STEP_FAILED = (43, 'ERROR', 'control step failed')
    INTERNAL_ERROR = (44, 'ERROR', 'internal error')
    # simulator
    SIM_RUNNING = (60, 'OK', 'running')
    SIM_WARNING = (61, 'WARN', 'simulator warning')

    @classmethod
    def of_step(cls, level):
        """Return the code of a core step with status ``level``."""
        return {'OK': cls.RUNNING, 'WARN': cls.STEP_WARNING, 'ERROR': cls.STEP_FAILED}[level]


#: ROS parameter types of a ParamSpec and the Python type of one element.
PARAM_TYPES = {'bool': bool, 'integer': int, 'double': float, 'string': str,
               'integer_array': int, 'double_array': float, 'string_array': str}


@dataclasses.dataclass(frozen=True)
class ParamSpec:
    """
    One ROS parameter: name, type, default, description (with units), range.

    ``type`` is a key of :data:`PARAM_TYPES`; ``min``/``max`` apply to each
    element of an array; ``choices`` lists the allowed values of a string;
    ``read_only`` parameters cannot change after start.  ``default`` None:
    the node supplies it at declaration (e.g. the robot's home pose).
    """

    name: str
    type: str
    default: object
    description: str
    min: object = None
    max: object = None
    read_only: bool = False
    choices: tuple = ()

    def __post_init__(self):
        """Refuse an unknown type (a typo in a table)."""
        if self.type not in PARAM_TYPES:
            raise ValueError(f'parameter {self.name}: type {self.type!r} is not one of '
                             f'{list(PARAM_TYPES)}')

    def problem(self, value):
        """Return why ``value`` is not acceptable for this parameter, or ''."""
        if self.type.endswith('_array'):
            if isinstance(value, (str, bytes)) or not hasattr(value, '__iter__'):
                return f'{self.name} = {value!r} must be a list'
            for item in value:
                reason = self._element_problem(item)
                if reason:
                    return reason
            return ''
        return self._element_problem(value)

    def _element_problem(self, value):
        kind = PARAM_TYPES[self.type]
        name = self.name
        if kind is bool:
            return '' if isinstance(value, bool) else f'{name} = {value!r} must be true or false'
        if kind is str:
            if not isinstance(value, str):
                return f'{name} = {value!r} must be a string'
            if self.choices and value not in self.choices:
                return f'{name} = {value!r} is not one of {list(self.choices)}'
            return ''
        integer = kind is int
        if isinstance(value, bool) or not isinstance(value, numbers.Real) or \
                (integer and not float(value).is_integer()):
            return f'{name} = {value!r} must be {"an integer" if integer else "a number"}'
        if not math.isfinite(value):
            return f'{name} = {value!r} is out of range [{self.min}, {self.max}] (not finite)'
        if (self.min is not None and value < self.min) or \
                (self.max is not None and value > self.max):
            return f'{name} = {value!r} is out of range [{self.min}, {self.max}]'
        return ''
