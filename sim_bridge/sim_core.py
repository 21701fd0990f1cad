"""
MuJoCo arm simulation core (no rclpy): velocity servos, state, Jacobian.

The arm is a robot description of :mod:`dlc_ros.robots` (default the UR5e);
sizes (n joints) come from it.  The figures below are the UR5e's.

One :meth:`ArmSim.step` is one control period (default 2 ms, the 500 Hz
publish period of DESIGN.md section 2) made of ``substeps`` physics steps
(default 2 x 1 ms, ``implicitfast`` integrator so the stiff velocity servos
stay stable).  The joint velocity command is held over the period, clamped
to the arm's joint speed limits (UR5e: |qdot| <= pi rad/s), and tracked by
the velocity servos of the arm's MJCF (:mod:`dlc_ros.robots.mjcf`; UR5e:
torque limited to 150 / 28 N m), gravity compensated.

Servo lag (``python -m sim_bridge.bench --no-node --lag``: home
configuration, a velocity step on one joint at a time, 1 ms physics step):
a small 0.2 rad/s step reaches 63 % within 1-2 control periods (2-4 ms) on
every joint and 95 % within 3-6 periods (6-12 ms; shoulder_lift and elbow are
the slowest).  A full pi rad/s step is torque limited (acceleration limited,
as on the real arm): 63 % after 22 / 36 / 12 ms on joints 1 / 2 / 3 and
2-4 ms on the wrists.  When every joint is driven at full speed at once the
coupling torques can exceed the 28 N m wrist limit and a wrist overshoots
pi rad/s by up to ~15 % for a few periods.

What is measured comes from :mod:`sim_bridge.sensor_model` (all off by
default, seeded): tool tip offset, pose rate, latency and noise, the
fresh-stamped pose delay of the fault tests and joint position noise.
:meth:`ArmSim.jacobian` is the exact Jacobian of the measured point (the
tool tip), joint velocities and efforts are exact.
"""

import mujoco
import numpy as np

from dlc_ros import robots
from sim_bridge.sensor_model import SensorModel, tip_position


class ArmSim:
    """
    An arm in MuJoCo driven by joint velocity commands.

    :param initial_positions: joint positions (n,) rad in the arm's joint
        order; None: the arm's home pose.
    :param control_period: duration (s) of one :meth:`step`.
    :param physics_timestep: requested MuJoCo time step (s); the period is
        split into ``round(control_period / physics_timestep)`` equal steps.
    :param pose_noise_std: std (m) of the Gaussian noise on the position.
    :param pose_delay_steps: delay (control periods) of the measured pose,
        stamped as fresh (fault injection).
    :param seed: seed of the noise generator.
    :param gravity: gravity on (compensated by the drives) when True.
    :param sensor: further :data:`sim_bridge.sensor_model.DEFAULTS` settings
        (pose_rate, pose_latency, tool_offset, joint_noise_std).
    :param robot: the arm, a name of :data:`dlc_ros.robots.ROBOTS` or a
        RobotDescription.
    """

    def __init__(self, initial_positions=None, control_period=0.002,
                 physics_timestep=0.001, pose_noise_std=0.0,
                 pose_delay_steps=0, seed=0, gravity=True, robot=robots.DEFAULT_ROBOT,
                 **sensor):
        if not control_period > 0.0 or not physics_timestep > 0.0:
            raise ValueError('control_period and physics_timestep must be > 0')
        self.robot = robots.get(robot) if isinstance(robot, str) else robot
        self.joint_names = self.robot.joint_names
        self.num_joints = self.robot.num_joints
        self.substeps = max(1, int(round(control_period / physics_timestep)))
        self.control_period = float(control_period)
        self.model = mujoco.MjModel.from_xml_string(
            self.robot.build_mjcf(timestep=control_period / self.substeps, gravity=gravity))
        self.data = mujoco.MjData(self.model)
        self._site = self.model.site('tool0').id
        self._body = int(self.model.site_bodyid[self._site])
        self._jacp = np.zeros((3, self.model.nv))
        self._quat = np.zeros(4)
        self.sensor = SensorModel(self.control_period, seed, pose_noise_std=pose_noise_std,
                                  pose_delay_steps=pose_delay_steps, **sensor)
        if initial_positions is None:
            initial_positions = self.robot.home
        self.initial_positions = check_positions(initial_positions, self.robot)
        self._velocity_limits = np.asarray(self.robot.velocity_limits, dtype=float)
        self.reset()

    # ----------------------------------------------------------------- setup
    def set_pose_corruption(self, noise_std, delay_steps):
        """Set the pose noise std (m) and delay (periods); takes effect at once."""
        self.set_sensor(pose_noise_std=noise_std, pose_delay_steps=delay_steps)

    def set_sensor(self, **changes):
        """
        Change sensor or tool settings (sensor_model.DEFAULTS keys) from the next sample on.

        A changed ``pose_delay_steps`` restarts the pose queue at the current
        measurement; a changed ``tool_offset`` (grasping a tool) moves the
        measured point and the Jacobian at once, samples already queued keep
        the old point.  ValueError names a bad value (nothing changes).
        """
        if self.sensor.configure(**changes):
            self.sensor.restart(self.step_count, *self._tip())

    @property
    def pose_noise_std(self):
        """Return the std (m) of the pose noise."""
        return self.sensor.settings['pose_noise_std']

    @property
    def pose_delay_steps(self):
        """Return the fresh-stamped pose delay (control periods)."""
        return self.sensor.delay_steps

    def reset(self, q=None, step_count=0):
        """Put the arm at rest at ``q`` (n,) (default: initial positions) at step_count."""
        q = self.initial_positions if q is None else check_positions(q, self.robot)
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = q
        self._command = np.zeros(self.num_joints)
        self.data.ctrl[:] = 0.0
        self.step_count = int(step_count)
        # Forward so the effort at rest is the holding torque.
        mujoco.mj_forward(self.model, self.data)
        self.sensor.reseed()
        self.sensor.restart(self.step_count, *self._tip())
        self._measured_q = self.sensor.joint_positions(self.data.qpos.copy())

    # --------------------------------------------------------------- command
    def set_velocity_command(self, qdot):
        """
        Hold the joint velocity command qdot (n,) rad/s from the next step on.

        Values are clamped to the joint speed limits.  A non-finite value or
        a wrong shape raises ValueError and leaves the previous command in
        place.  Return the command actually applied (n,).
        """
        cmd = np.asarray(qdot, dtype=float)
        if cmd.shape != (self.num_joints,):
            raise ValueError(f'expected {self.num_joints} joint velocities, '
                             f'got shape {cmd.shape}')
        if not np.all(np.isfinite(cmd)):
            raise ValueError('non-finite joint velocity command')
        self._command = np.clip(cmd, -self._velocity_limits, self._velocity_limits)
        return self._command.copy()

    @property
    def command(self):
        """Return the held (clamped) joint velocity command, shape (n,), rad/s."""
        return self._command.copy()

    # -------------------------------------------------------------- stepping
    def step(self):
        """Advance one control period with the held command."""
        self.data.ctrl[:] = self._command
        mujoco.mj_step(self.model, self.data, self.substeps)
        # mj_step leaves positional quantities at the start of its last
        # substep: recompute them for the new qpos (pose, Jacobian).
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)
        self.step_count += 1
        self.sensor.sample(self.step_count, *self._tip())
        self._measured_q = self.sensor.joint_positions(self.data.qpos.copy())

    def step_for(self, seconds):
        """Advance ``round(seconds / control_period)`` periods; return the count."""
        n = int(round(seconds / self.control_period))
        for _ in range(n):
            self.step()
        return n

    # ----------------------------------------------------------------- state
    @property
    def time(self):
        """Return the simulated seconds: step count x control period."""
        return self.step_count * self.control_period

    @property
    def q(self):
        """Return the joint positions (n,) rad."""
        return self.data.qpos.copy()

    @property
    def qdot(self):
        """Return the joint velocities (n,) rad/s."""
        return self.data.qvel.copy()

    @property
    def effort(self):
        """Return the joint torques (n,) N m applied by the drives (incl. gravity)."""
        return self.data.qfrc_actuator.copy()

    @property
    def measured_q(self):
        """Return the published joint positions (n,) rad (q + joint_noise_std noise)."""
        return self._measured_q.copy()

    @property
    def true_tool0_position(self):
        """Return the exact tool0 position (3,) m in ``base``."""
        return self.data.site_xpos[self._site].copy()

    @property
    def true_point_position(self):
        """Return the exact position (3,) m of the measured point (tool tip)."""
        return self._tip()[0]

    @property
    def pose_samples(self):
        """Return the PoseSample(s) released this period (stamps in control periods)."""
        return list(self.sensor.released)

    @property
    def tool0_position(self):
        """Return the latest released measured position (3,) m of the point (tool tip)."""
        latest = self.sensor.latest
        return None if latest is None else latest.position.copy()

    @property
    def tool0_quaternion(self):
        """Return the latest released measured orientation, quaternion (x, y, z, w)."""
        latest = self.sensor.latest
        return None if latest is None else latest.quaternion.copy()

    def jacobian(self):
        """Return the exact 3 x n position Jacobian of the measured point (tool tip)."""
        if np.any(self.sensor.tool_offset):
            mujoco.mj_jac(self.model, self.data, self._jacp, None, self._tip()[0], self._body)
        else:
            mujoco.mj_jacSite(self.model, self.data, self._jacp, None, self._site)
        return self._jacp.copy()

    def _tip(self):
        """Return (position (3,), quaternion xyzw (4,)) of the tool tip, exact."""
        pos = tip_position(self.data.site_xpos[self._site], self.data.site_xmat[self._site],
                           self.sensor.tool_offset)
        mujoco.mju_mat2Quat(self._quat, self.data.site_xmat[self._site])
        w, x, y, z = self._quat
        return pos, np.array([x, y, z, w])


def check_positions(q, robot=robots.DEFAULT_ROBOT):
    """Return q as a float array (n,) or raise ValueError naming the problem."""
    robot = robots.get(robot) if isinstance(robot, str) else robot
    reason = robot.limit_problem(q, 'initial_positions')
    if reason:
        raise ValueError(reason)
    return np.asarray(q, dtype=float)
