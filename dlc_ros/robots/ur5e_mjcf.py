"""
UR5e MJCF generated from Universal Robots' published DH table and inertias.

Frames.  The MuJoCo world frame is the DH ``base`` frame.  Each link body i
(1..6) sits at the DH frame i-1 rotated by its joint, i.e. at
``T_{i-1} Rz(q_i)``; its child is placed at the constant remainder of the
standard DH transform ``Tz(d_i) Tx(a_i) Rx(alpha_i)`` (position ``(a_i, 0,
d_i)``, rotation ``Rx(alpha_i)``).  So body i+1 is exactly DH frame i, and the
``tool0`` site (in body 6 at ``(a_6, 0, d_6)``) is exactly the DH flange frame
of :func:`dlc_ros.robots.ur5e.tool0_pose`.

Inertia.  Masses, centres of mass and inertia tensors of ur_description's
``config/ur5e/physical_parameters.yaml`` (Universal_Robots_ROS2_Description).
That file states the centres of mass as ``model`` values, which are the
numbers of UR's DH article expressed in the DH link frames i (the yaml
re-maps them to the URDF link frames); the inertia tensors are given in the
inertial frame rotated by the yaml's ``rotation`` entries, which coincides
with DH frame i as well.  Both are therefore used here in DH frame i and
transformed into the body frame.

Actuation (DESIGN.md section 3).  One MuJoCo ``velocity`` actuator per joint,
``force = kv (u - qdot)``, ``ctrlrange`` +-pi rad/s.  Joint torques are
limited by the joint's ``actuatorfrcrange`` (150 N m joints 1-3, 28 N m
joints 4-6), which MuJoCo applies to the sum of the servo force and the
gravity compensation (bodies have ``gravcomp="1"``, joints
``actuatorgravcomp="true"``), as in a real drive where holding the arm uses
part of the motor torque.  Armature (reflected rotor inertia) and joint
damping are assumed values (UR does not publish them).  Geoms are visual
only (contype/conaffinity 0, no mass).
"""

import numpy as np

from dlc_ros.robots.ur5e import A, ALPHA, D, JOINT_NAMES

#: Link masses (kg): base, shoulder, upper_arm, forearm, wrist_1..3.
MASSES = (4.0, 3.761, 8.058, 2.846, 1.37, 1.3, 0.365)

#: Centres of mass (m) of links 1..6 in DH frame i (yaml ``model`` values).
COMS = (
    (0.0, -0.02561, 0.00193),
    (0.2125, 0.0, 0.11336),
    (0.15, 0.0, 0.0265),
    (0.0, -0.0018, 0.01634),
    (0.0, 0.0018, 0.01634),
    (0.0, 0.0, -0.001159),
)

#: Inertia tensors (kg m^2) of links 1..6: ixx, iyy, izz, ixy, ixz, iyz.
INERTIAS = (
    (0.00700210, 0.00648091, 0.00657286, 0.00000073, -0.00001053, 0.00049994),
    (0.01505885, 0.33388086, 0.33247207, -0.00005400, 0.00000563, -0.00000181),
    (0.00399632, 0.07879254, 0.07848510, -0.00001365, 0.00137272, -0.00000660),
    (0.00165491, 0.00135962, 0.00126279, -0.00000282, -0.00000438, 0.00010157),
    (0.00135617, 0.00127827, 0.00096614, -0.00000274, 0.00000444, -0.00005048),
    (0.00018694, 0.00018908, 0.00025756, 0.00000006, -0.00000017, -0.00000092),
)

#: Torque limits (N m), UR5e data sheet: size-3 joints 150, size-1 joints 28.
TORQUE_LIMITS = (150.0, 150.0, 150.0, 28.0, 28.0, 28.0)

#: Joint speed limit (rad/s) of every UR5e joint.
VELOCITY_LIMIT = np.pi

#: Joint position limits (rad): +-2 pi, elbow +-pi (ur_description).
POSITION_LIMITS = (2 * np.pi, 2 * np.pi, np.pi, 2 * np.pi, 2 * np.pi, 2 * np.pi)

#: Velocity-servo gains kv (N m s/rad): time constants of a few milliseconds
#: (measured values in sim_bridge.sim_core).  Kept to kv * timestep / M_jj of
#: about 1 or less at a 1 ms step (wrist_3: M_jj ~ 0.02 kg m^2): stiffer wrist
#: gains oscillate against the torque clamp of implicitfast (seen at kv 50).
SERVO_GAINS = (800.0, 1200.0, 400.0, 40.0, 25.0, 15.0)

#: Assumed reflected rotor inertia (kg m^2) and viscous damping (N m s/rad).
ARMATURE = (0.2, 0.2, 0.1, 0.02, 0.02, 0.02)
DAMPING = (0.1, 0.1, 0.1, 0.01, 0.01, 0.01)

#: Radii (m) of the visual capsules of links 1..6.
_RADII = (0.06, 0.054, 0.04, 0.045, 0.045, 0.04)


def _rx(alpha):
    """Return the 3x3 rotation about x by alpha."""
    c, s = np.cos(alpha), np.sin(alpha)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _fmt(values):
    """Format numbers for MJCF attributes (full double precision)."""
    return ' '.join(repr(float(v)) for v in values)


def _quat_rx(alpha):
    """Return the MuJoCo quaternion (w, x, y, z) of Rx(alpha)."""
    return (np.cos(alpha / 2), np.sin(alpha / 2), 0.0, 0.0)


def _inertial(i):
    """Return the <inertial> element of link i+1 expressed in body i+1."""
    rot = _rx(ALPHA[i])
    offset = np.array([A[i], 0.0, D[i]])
    pos = offset + rot @ np.array(COMS[i])
    ixx, iyy, izz, ixy, ixz, iyz = INERTIAS[i]
    tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    t = rot @ tensor @ rot.T
    full = (t[0, 0], t[1, 1], t[2, 2], t[0, 1], t[0, 2], t[1, 2])
    return (f'<inertial pos="{_fmt(pos)}" mass="{MASSES[i + 1]!r}" '
            f'fullinertia="{_fmt(full)}"/>')


def _link_geom(i):
    """Return a visual capsule along the constant part of DH transform i."""
    start = np.zeros(3)
    end = np.array([A[i], 0.0, D[i]])
    if np.linalg.norm(end - start) < 1e-9:
        return ''
    return (f'<geom type="capsule" size="{_RADII[i]!r}" '
            f'fromto="{_fmt(np.r_[start, end])}"/>')


def _body(i, inner):
    """
    Return link body i+1 (joint i+1) wrapping the bodies further out.

    Body 1 sits at the world origin; body i+1 > 1 is placed at DH frame i in
    its parent, the constant part ``Tz(d_i) Tx(a_i) Rx(alpha_i)``.
    """
    name = JOINT_NAMES[i]
    lim = POSITION_LIMITS[i]
    tau = TORQUE_LIMITS[i]
    place = ''
    if i > 0:
        place = (f' pos="{_fmt((A[i - 1], 0.0, D[i - 1]))}"'
                 f' quat="{_fmt(_quat_rx(ALPHA[i - 1]))}"')
    site = ''
    if i == 5:
        site = (f'<site name="tool0" pos="{_fmt((A[i], 0.0, D[i]))}" '
                f'quat="{_fmt(_quat_rx(ALPHA[i]))}" size="0.01"/>')
    return (
        f'<body name="{name.replace("_joint", "_link")}"{place} gravcomp="1">'
        f'{_inertial(i)}'
        f'<joint name="{name}" axis="0 0 1" range="{-lim!r} {lim!r}" '
        f'armature="{ARMATURE[i]!r}" damping="{DAMPING[i]!r}" '
        f'actuatorfrcrange="{-tau!r} {tau!r}" actuatorgravcomp="true"/>'
        f'{_link_geom(i)}{site}{inner}</body>'
    )


def build_mjcf(timestep=0.001, gravity=True):
    """
    Return the UR5e MJCF as an XML string.

    :param timestep: physics time step (s).
    :param gravity: gravity on (-9.81 m/s^2 along base z) when True.
    """
    inner = ''
    for i in reversed(range(6)):
        inner = _body(i, inner)
    g = -9.81 if gravity else 0.0
    actuators = ''.join(
        f'<velocity name="{n}_servo" joint="{n}" kv="{SERVO_GAINS[k]!r}" '
        f'ctrlrange="{-VELOCITY_LIMIT!r} {VELOCITY_LIMIT!r}"/>'
        for k, n in enumerate(JOINT_NAMES))
    return (
        '<mujoco model="ur5e_dh">'
        '<compiler angle="radian" autolimits="true" inertiafromgeom="false"/>'
        f'<option timestep="{timestep!r}" gravity="0 0 {g!r}" '
        'integrator="implicitfast"/>'
        '<default><geom contype="0" conaffinity="0" mass="0" '
        'rgba="0.6 0.65 0.7 1"/></default>'
        '<worldbody>'
        f'<geom name="base_link" type="cylinder" size="0.06 0.025" '
        f'pos="0 0 0.025"/>'
        f'{inner}'
        '</worldbody>'
        f'<actuator>{actuators}</actuator>'
        '</mujoco>'
    )
