"""
A closed loop on real topics with a place to inject faults (test_faults_*.py).

:class:`Loop` runs the simulator (in-process :class:`SimNode`, or a child
process), the controller (in-process, or a child process) and a probe that
publishes the desired trajectory and watches every output.  With
``relay=True`` the controller listens on ``/faulty/joint_states`` and
``/faulty/pose`` and a :class:`FaultRelay` forwards the simulator's messages
there through a replaceable fault function, so a test can reorder, drop,
corrupt or multiply the measurements the controller sees.

Every command on ``/forward_velocity_controller/commands`` is kept by a
:class:`CommandCheck`; :meth:`Loop.assert_commands_safe` checks all of them
(6 finite values within the velocity limit), which every fault test calls.
"""

import copy
import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped, Vector3Stamped
from harness import Collector, MatchedPublisher, NodeProcess, wait_for
import numpy as np
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import MultiDOFJointTrajectory

from dlc_ros.nodes.controller_node import ControllerNode
from dlc_ros.ros import conversions as cv
from dlc_ros.ros.qos import SENSOR_QOS, TRAJECTORY_PUB_QOS
from sim_bridge.sim_node import SimNode
from dlc_ros.robots.ur5e import HOME_Q, tool0_position

COMMANDS = '/forward_velocity_controller/commands'
FAULTY_JS, FAULTY_POSE = '/faulty/joint_states', '/faulty/pose'
LEVEL = {'OK': DiagnosticStatus.OK, 'WARN': DiagnosticStatus.WARN,
         'ERROR': DiagnosticStatus.ERROR}
MAX_JOINT_VELOCITY = 1.0  # rad/s, the controller default every test keeps
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
#: Controller settings of the loop: quick diagnostics, watchdog well above a
#: loaded machine's scheduling hiccups (tests that need it lower it).
#: 100 Hz keeps the loop quick; the paper's gains in tracking mode (k_p = 10).
CONTROLLER = dict(publish_diagnostics_rate=20.0, joint_state_timeout=2.0, pose_timeout=2.0,
                  control_period=0.01, variant='tracking', kp_initial=10.0, kp_final=10.0)
SIM = dict(mode='lockstep', publish_rate=100.0, publish_jacobian=False,
           lockstep_timeout=0.05, diagnostics_period=0.1)
PERIOD = 0.01  # s, the simulator's control period above


def stamp_sec(msg):
    """Return header.stamp of ``msg`` in seconds."""
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def ros_args(values):
    """Turn {name: value} into ``-p name:=value`` arguments for a child process."""
    out = []
    for name, value in values.items():
        text = str(value).lower() if isinstance(value, bool) else str(value)
        out += ['-p', f'{name}:={text}']
    return out


class CommandCheck(Collector):
    """Collector of the velocity commands; :meth:`violations` lists unsafe ones."""

    def violations(self, limit=MAX_JOINT_VELOCITY):
        """Return (index, reason) for every command that is not 6 finite safe values."""
        bad = []
        for i, msg in enumerate(self.all()):
            v = list(msg.data)
            if len(v) != 6:
                bad.append((i, f'{len(v)} values'))
            elif not all(math.isfinite(a) for a in v):
                bad.append((i, f'non-finite {v}'))
            elif max(abs(a) for a in v) > limit * (1.0 + 1e-9):
                bad.append((i, f'beyond {limit} rad/s: {v}'))
        return bad


class FaultRelay(Node):
    """
    Forward the simulator's measurements to the controller through a fault.

    ``js_fault`` / ``pose_fault`` map one received message to the list of
    messages to forward (default: itself); replace them at any time.
    """

    def __init__(self, context):
        super().__init__('fault_relay', context=context)
        self.js_fault = self.pose_fault = None
        self.js_out = self.create_publisher(JointState, FAULTY_JS, SENSOR_QOS)
        self.pose_out = self.create_publisher(PoseStamped, FAULTY_POSE, SENSOR_QOS)
        self.create_subscription(JointState, '/joint_states', self._on_js, SENSOR_QOS)
        self.create_subscription(PoseStamped, '/tcp_pose_broadcaster/pose', self._on_pose,
                                 SENSOR_QOS)
        self.forwarded = 0

    def _on_js(self, msg):
        for out in (self.js_fault or _same)(msg):
            self.js_out.publish(out)
        self.forwarded += 1

    def _on_pose(self, msg):
        for out in (self.pose_fault or _same)(msg):
            self.pose_out.publish(out)


def _same(msg):
    return [msg]


def duplicates(n):
    """Return a fault that forwards every message ``n`` times (a burst of n x the rate)."""
    return lambda msg: [copy.deepcopy(msg) for _ in range(n)]


class Loop:
    """Simulator + controller + trajectory probe on real topics (see module docstring)."""

    def __init__(self, ros, relay=False, sim=None, controller=None, sim_process=False,
                 controller_process=False, log_dir=None):
        self.ros = ros
        self.sim_values = dict(SIM, **(sim or {}))
        self.ctrl_values = dict(CONTROLLER, **(controller or {}))
        self.log_dir = log_dir
        self.relay = ros.add(FaultRelay(ros.context)) if relay else None
        probe = self.probe = ros.node('fault_probe')
        self.commands, self.diag = CommandCheck(), Collector()
        self.states, self.errors = Collector(), Collector()
        probe.create_subscription(Float64MultiArray, COMMANDS, self.commands, RELIABLE)
        probe.create_subscription(DiagnosticArray, '/diagnostics', self.diag, RELIABLE)
        probe.create_subscription(JointState, '/joint_states', self.states, RELIABLE)
        probe.create_subscription(Vector3Stamped, '/dlc_controller/tracking_error',
                                  self.errors, RELIABLE)
        self.traj_pub = MatchedPublisher(probe.create_publisher(
            MultiDOFJointTrajectory, '/dlc_controller/trajectory', TRAJECTORY_PUB_QOS),
            timeout=60.0)
        self.cmd_pub = probe.create_publisher(Float64MultiArray, COMMANDS, RELIABLE)
        self.js_pub = probe.create_publisher(
            JointState, FAULTY_JS if relay else '/joint_states', RELIABLE)
        self.pose_pub = probe.create_publisher(
            PoseStamped, FAULTY_POSE if relay else '/tcp_pose_broadcaster/pose', RELIABLE)
        self.sim = self.sim_proc = self.ctrl = self.ctrl_proc = None
        self.start_controller(process=controller_process)
        self.start_sim(process=sim_process)

    # --------------------------------------------------------------- nodes
    def _remaps(self):
        if not self.relay:
            return []
        return ['-r', f'/joint_states:={FAULTY_JS}', '-r',
                f'/tcp_pose_broadcaster/pose:={FAULTY_POSE}']

    def start_controller(self, process=False, **overrides):
        """Start the controller (in-process node or child process) with overrides."""
        values = dict(self.ctrl_values, **overrides)
        if process:
            log = f'{self.log_dir}/controller.log' if self.log_dir else None
            self.ctrl_proc = NodeProcess('dlc_ros.nodes.controller_node',
                                         ros_args=ros_args(values) + self._remaps(),
                                         log_path=log)
            return self.ctrl_proc
        params = [Parameter(k, value=v) for k, v in values.items()]
        cli = ['--ros-args', *self._remaps()] if self.relay else None
        self.ctrl = self.ros.add(ControllerNode(context=self.ros.context,
                                                parameter_overrides=params, cli_args=cli))
        return self.ctrl

    def start_sim(self, process=False):
        """Start the simulator (in-process node or child process)."""
        if process:
            log = f'{self.log_dir}/sim.log' if self.log_dir else None
            self.sim_proc = NodeProcess('sim_bridge.sim_node',
                                        ros_args=ros_args(self.sim_values), log_path=log)
            return self.sim_proc
        params = [Parameter(k, value=v) for k, v in self.sim_values.items()]
        self.sim = self.ros.add(SimNode(context=self.ros.context,
                                        parameter_overrides=params))
        return self.sim

    def remove(self, node):
        """Destroy an in-process node now (as if it had gone away)."""
        self.ros.executor.remove_node(node)
        self.ros._nodes.remove(node)
        node.destroy_node()

    # ---------------------------------------------------------- trajectory
    def send_move(self, offset=(0.0, 0.0, 0.01), duration=2.0, start=None, **kwargs):
        """Publish a straight move from ``start`` (home) by ``offset`` m over ``duration`` s."""
        x0 = tool0_position(HOME_Q) if start is None else np.asarray(start, float)
        x1 = x0 + np.asarray(offset, float)
        times = np.linspace(0.0, duration, 21)
        s = times / duration
        shape = 10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5  # minimum jerk, rest to rest
        rate = (30 * s ** 2 - 60 * s ** 3 + 30 * s ** 4) / duration
        positions = x0 + shape[:, None] * (x1 - x0)
        velocities = rate[:, None] * (x1 - x0)
        return self.send_trajectory(times, positions, velocities, **kwargs)

    def send_trajectory(self, times, positions, velocities=None, **kwargs):
        """Publish a trajectory built from arrays (kwargs: frame_id, joint, stamp)."""
        msg = cv.trajectory_msg(times, positions, velocities, **kwargs)
        self.traj_pub.publish(msg)
        return msg

    # ------------------------------------------------------------- queries
    def sim_time(self):
        """Return the stamp of the last joint state the simulator published (s)."""
        last = self.states.last()
        return stamp_sec(last) if last is not None else 0.0

    def run_for(self, seconds, timeout=60.0):
        """Wait until the simulated time advanced by ``seconds``."""
        t0 = self.sim_time()
        wait_for(lambda: self.sim_time() >= t0 + seconds, timeout,
                 f'{seconds} s of simulated time')

    def tracking(self, timeout=30.0):
        """Wait until the in-process controller steps a trajectory (non-zero commands)."""
        wait_for(lambda: self.ctrl.tracker.active and self.ctrl.board.counter('steps') > 5,
                 timeout, 'controller tracking the trajectory')

    def last_command(self):
        """Return the last command (6,) seen on the topic."""
        return np.array(self.commands.last().data)

    def wait_diag(self, who, level, text='', timeout=30.0, after=0):
        """Wait for a /diagnostics status of ``who`` at ``level`` mentioning ``text``."""
        def found():
            for arr in self.diag.all()[after:]:
                for st in arr.status:
                    if who not in st.name or st.level != LEVEL[level]:
                        continue
                    # the reason is the message, or a key/value such as last_event
                    if text in st.message or any(text in kv.value for kv in st.values):
                        return st
            return None
        return wait_for(found, timeout, f'{level} from {who} mentioning {text!r}')

    def wait_status(self, who, status, text, timeout=30.0):
        """
        Wait until a /diagnostics entry of ``who`` reported ``status`` with ``text``.

        Looks at every entry received so far (a status seen once is found, also
        if it has changed since), at the current-status key/values: the level
        of an entry can be a worse event of its period.  Return the index of
        that array in :attr:`diag`.
        """
        def found():
            for i, arr in enumerate(self.diag.all()):
                for st in arr.status:
                    values = {kv.key: kv.value for kv in st.values}
                    if (who in st.name and values.get('status') == status
                            and text in values.get('reason', '')):
                        return i + 1  # never 0, which wait_for takes as not found
            return None
        return wait_for(found, timeout, f'status {status} of {who} mentioning {text!r}') - 1

    def assert_commands_safe(self):
        """Every command seen: 6 finite values within the velocity limit."""
        assert len(self.commands) > 0, 'no command was published'
        bad = self.commands.violations()
        assert not bad, f'{len(bad)} unsafe commands, first {bad[:3]}'

    def stop(self):
        """Stop the child processes (in-process nodes go with the harness)."""
        for proc in (self.ctrl_proc, self.sim_proc):
            if proc is not None:
                proc.stop()


@pytest.fixture(scope='session')
def home_weights(tmp_path_factory):
    """Weights pre-trained near home, so the loop tracks from the first second."""
    from controller_support import pretrain_near_home
    path = str(tmp_path_factory.mktemp('fault_weights') / 'home.npz')
    assert pretrain_near_home(path) < 0.01
    return path


@pytest.fixture
def make_loop(ros, tmp_path, home_weights):
    """Build :class:`Loop` objects (home weights); child processes are stopped afterwards."""
    loops = []

    def make(**kwargs):
        kwargs.setdefault('log_dir', str(tmp_path))
        kwargs['controller'] = dict({'weights_file': home_weights},
                                    **(kwargs.get('controller') or {}))
        loop = Loop(ros, **kwargs)
        loops.append(loop)
        return loop
    yield make
    for loop in loops:
        loop.stop()
