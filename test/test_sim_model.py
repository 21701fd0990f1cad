"""The generated UR5e MJCF against the DH kinematics and the UR5e data (DESIGN.md section 3)."""

import mujoco
import numpy as np
import pytest

from dlc_ros import robots
from dlc_ros.robots import ur5e_mjcf as ur5e_model
from dlc_ros.robots.ur5e import HOME_Q, JOINT_NAMES, tool0_pose


@pytest.fixture(scope='module')
def model():
    return mujoco.MjModel.from_xml_string(ur5e_model.build_mjcf())


def test_tool0_site_is_dh_flange(model):
    """tool0 position (1e-6 m) and orientation equal the DH forward kinematics."""
    data = mujoco.MjData(model)
    site = model.site('tool0').id
    rng = np.random.default_rng(4)
    for q in rng.uniform(-np.pi, np.pi, size=(300, 6)):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        pose = tool0_pose(q)
        np.testing.assert_allclose(data.site_xpos[site], pose[:3, 3], atol=1e-6)
        np.testing.assert_allclose(data.site_xmat[site].reshape(3, 3), pose[:3, :3], atol=1e-9)


def test_joints_masses_and_limits(model):
    """Joint names in UR order, published masses, UR5e speed and torque limits."""
    assert [model.joint(i).name for i in range(model.njnt)] == list(JOINT_NAMES)
    np.testing.assert_allclose(model.body_mass[1:], ur5e_model.MASSES[1:])
    np.testing.assert_allclose(model.actuator_ctrlrange, [[-np.pi, np.pi]] * 6)
    np.testing.assert_allclose(model.jnt_actfrcrange[:, 1], [150, 150, 150, 28, 28, 28])
    assert np.all(model.geom_contype == 0) and np.all(model.geom_conaffinity == 0)
    assert model.opt.gravity[2] < -9.0


def test_gravity_compensated_arm_holds_still(model):
    """With zero command and gravity on, the arm stays at home (drives hold it)."""
    data = mujoco.MjData(model)
    data.qpos[:] = HOME_Q
    for _ in range(1000):
        mujoco.mj_step(model, data)
    np.testing.assert_allclose(data.qpos, HOME_Q, atol=1e-6)
    # The drives carry the arm's weight: shoulder_lift and elbow torque is non-zero.
    assert abs(data.qfrc_actuator[1]) > 10.0 and abs(data.qfrc_actuator[2]) > 5.0


def test_centre_of_mass_matches_table():
    """Each link's CoM in the world equals DH frame i times the table value (frame check)."""
    model = mujoco.MjModel.from_xml_string(ur5e_model.build_mjcf())
    data = mujoco.MjData(model)
    q = np.array([0.3, -1.0, 1.2, -0.5, 0.7, 0.2])
    data.qpos[:] = q
    mujoco.mj_kinematics(model, data)
    from dlc_ros.robots.ur5e import link_frames
    frames = link_frames(q)
    for i in range(6):
        expected = frames[i + 1] @ np.r_[ur5e_model.COMS[i], 1.0]
        np.testing.assert_allclose(data.xipos[i + 1], expected[:3], atol=1e-9)


@pytest.mark.parametrize('name', robots.ROBOTS)
def test_every_robot_model_matches_its_description(name):
    """tool0 is the DH flange, joints and limits are the description's, gravity is held."""
    robot = robots.get(name)
    arm = mujoco.MjModel.from_xml_string(robot.build_mjcf())
    data = mujoco.MjData(arm)
    site = arm.site('tool0').id
    assert [arm.joint(i).name for i in range(arm.njnt)] == list(robot.joint_names)
    np.testing.assert_allclose(arm.jnt_range, np.c_[robot.lower, robot.upper])
    np.testing.assert_allclose(arm.actuator_ctrlrange[:, 1], robot.velocity_limits)
    rng = np.random.default_rng(5)
    for q in rng.uniform(robot.lower, robot.upper, size=(100, robot.num_joints)):
        data.qpos[:] = q
        mujoco.mj_kinematics(arm, data)
        pose = robot.tool0_pose(q)
        np.testing.assert_allclose(data.site_xpos[site], pose[:3, 3], atol=1e-9)
        np.testing.assert_allclose(data.site_xmat[site].reshape(3, 3), pose[:3, :3], atol=1e-9)
    mujoco.mj_resetData(arm, data)
    data.qpos[:] = robot.home
    for _ in range(1000):
        mujoco.mj_step(arm, data)
    np.testing.assert_allclose(data.qpos, robot.home, atol=1e-6)
    assert not robot.limit_problem(robot.home)


def test_panda_flange_at_the_ready_pose():
    """Franka's ready pose puts the flange 0.307 m in front of the base, 0.590 m up."""
    panda = robots.get('panda')
    np.testing.assert_allclose(panda.tool0_position(panda.home), [0.30689, 0.0, 0.59028],
                               atol=1e-5)
