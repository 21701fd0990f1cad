"""
Helpers for the controller node tests: a scripted robot on real topics.

:class:`FakeRobot` publishes ``/joint_states`` and ``/tcp_pose_broadcaster/pose``
with explicit stamps (a kinematic UR5e from ``dlc_ros.robots.ur5e``),
sends trajectories, and collects what the controller publishes.  Every
``send`` waits for the command that answers it, so tests advance in lockstep
without sleeping.
"""

import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, PoseStamped
from harness import Collector, MatchedPublisher, wait_for
import numpy as np
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import MultiDOFJointTrajectory

from dlc_ros.nodes.controller_node import ControllerNode
from dlc_ros.ros import conversions as cv
from dlc_ros.ros.qos import TRAJECTORY_PUB_QOS
from dlc_ros.robots.ur5e import HOME_Q, JOINT_NAMES, tool0_position

# Watchdog far away unless a test wants it, so every command answers a sent state.
FAST = dict(publish_diagnostics_rate=20.0, joint_state_timeout=30.0, pose_timeout=30.0)


def make_controller(ros, **overrides):
    """Create a ControllerNode in the harness context with parameter overrides."""
    values = dict(FAST)
    values.update(overrides)
    params = [Parameter(k, value=v) for k, v in values.items()]
    return ros.add(ControllerNode(context=ros.context, parameter_overrides=params))


class FakeRobot:
    """Scripted joint states and poses; collects the controller's outputs."""

    def __init__(self, ros, name='fake_robot'):
        node = self.node = ros.node(name)
        qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
        self.js_pub = node.create_publisher(JointState, '/joint_states', qos)
        self.pose_pub = node.create_publisher(PoseStamped, '/tcp_pose_broadcaster/pose', qos)
        self.traj_pub = MatchedPublisher(node.create_publisher(
            MultiDOFJointTrajectory, '/dlc_controller/trajectory', TRAJECTORY_PUB_QOS))
        self.commands, self.diag, self.desired = Collector(), Collector(), Collector()
        self.cmd_sub = node.create_subscription(
            Float64MultiArray, '/forward_velocity_controller/commands', self.commands, qos)
        node.create_subscription(DiagnosticArray, '/diagnostics', self.diag, qos)
        node.create_subscription(PointStamped, '/dlc_controller/desired_position',
                                 self.desired, qos)
        self.q = HOME_Q.copy()
        self.t = 1.0

    def wait_connected(self, timeout=10.0):
        """Wait until the controller answers a first state (its 'first joint state')."""
        wait_for(lambda: self.js_pub.get_subscription_count() > 0
                 and self.pose_pub.get_subscription_count() > 0
                 and self.traj_pub.get_subscription_count() > 0
                 and self.cmd_sub.get_publisher_count() > 0,
                 timeout, 'controller discovery')
        # matching is not symmetric in time: repeat a first state until it is answered
        deadline = time.monotonic() + timeout
        while True:
            try:
                return self.send(timeout=0.5)
            except AssertionError:
                if time.monotonic() > deadline:
                    raise

    def joint_state(self, t, q, qdot, names=JOINT_NAMES):
        """Build a JointState (names in the given order) at time t."""
        msg = JointState()
        msg.header.stamp = cv.sec_to_time(t)
        lookup = dict(zip(JOINT_NAMES, range(6)))
        msg.name = list(names)
        msg.position = [float(q[lookup[n]]) if n in lookup else 0.5 for n in names]
        msg.velocity = [float(qdot[lookup[n]]) if n in lookup else 0.0 for n in names]
        return msg

    def pose(self, t, x):
        """Build a PoseStamped at time t, position x."""
        msg = PoseStamped()
        msg.header.stamp = cv.sec_to_time(t)
        msg.header.frame_id = 'base'
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(v) for v in x)
        msg.pose.orientation.w = 1.0
        return msg

    def send(self, dt=0.002, qdot=None, names=JOINT_NAMES, x=None, q=None, pose_first=True,
             stamp=None, timeout=10.0, expect_reply=True):
        """
        Publish one pose + joint state pair and return the command that answers it.

        Advances the stamp by ``dt`` (or uses ``stamp``) and integrates the
        last command into the kinematic arm unless ``q`` is given.  With
        ``expect_reply`` False it returns None without waiting for a command.
        """
        self.t = self.t + dt if stamp is None else stamp
        q = self.q if q is None else np.asarray(q, float)
        qdot = np.zeros(6) if qdot is None else np.asarray(qdot, float)
        x = tool0_position(q) if x is None else np.asarray(x, float)
        n = len(self.commands)
        msgs = [self.pose_pub, self.js_pub]
        args = [self.pose(self.t, x), self.joint_state(self.t, q, qdot, names)]
        if not pose_first:
            msgs.reverse()
            args.reverse()
        for pub, msg in zip(msgs, args):
            pub.publish(msg)
        if not expect_reply:
            return None
        wait_for(lambda: len(self.commands) > n, timeout, 'a command answering the state')
        return np.array(self.commands.last().data)

    def step_kinematic(self, cmd, dt=0.002):
        """Integrate a command into the arm and send the next state with its velocity."""
        self.q = self.q + np.asarray(cmd) * dt
        return self.send(dt=dt, qdot=cmd)

    def send_trajectory(self, times, positions, velocities=None, **kwargs):
        """Publish a desired trajectory built from arrays (kwargs: frame_id, joint)."""
        msg = cv.trajectory_msg(times, positions, velocities, **kwargs)
        self.traj_pub.publish(msg)
        return msg

    def wait_diag(self, pred, timeout=10.0, what='diagnostics'):
        """Wait for a /diagnostics status of the controller satisfying ``pred``."""
        def found():
            for arr in self.diag.all():
                for st in arr.status:
                    if 'dlc_controller' in st.name and pred(st):
                        return st
            return None
        return wait_for(found, timeout, what)


def pretrain_near_home(path, samples=600, epochs=200, seed=0):
    """
    Pre-train the paper's network near home on exact UR5e kinematics; write ``path``.

    Dataset: q = home +- 0.15 rad on the 3 major axes (wrists at home), random
    qdot, xdot = J(q) qdot from ``dlc_ros.robots.ur5e`` (Section 4's pre-training,
    with a known plant standing in for collected data).  Returns the final loss.
    """
    from dlc_ros.core.config import ControllerConfig
    from dlc_ros.core.controller import DeepJacobianController
    from dlc_ros.core.dataset import make_dataset
    from dlc_ros.core.pretrain import pretrain
    from dlc_ros.robots.ur5e import position_jacobian

    rng = np.random.default_rng(seed)
    qs = HOME_Q[:3] + rng.uniform(-0.15, 0.15, (samples, 3))
    qd = rng.normal(0.0, 0.3, (samples, 3))
    xd = np.array([position_jacobian(np.r_[q, HOME_Q[3:]])[:, :3] @ v for q, v in zip(qs, qd)])
    ctrl = DeepJacobianController(ControllerConfig(), 3, 3)
    result = pretrain(ctrl.network, make_dataset(qs, qd, xd), epochs=epochs,
                      learning_rate=1e-2, seed=seed)
    ctrl.save(path, {'source': 'test pretrain near home'})
    return result.final_loss
