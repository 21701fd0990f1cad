"""
MJCF of a standard-DH arm: one body per joint, velocity servos, gravity compensated.

Frames.  The MuJoCo world frame is the DH ``base`` frame.  Each link body i
(1..n) sits at the DH frame i-1 rotated by its joint, i.e. at
``T_{i-1} Rz(q_i)``; its child is placed at the constant remainder of the
standard DH transform ``Tz(d_i) Tx(a_i) Rx(alpha_i)`` (position ``(a_i, 0,
d_i)``, rotation ``Rx(alpha_i)``).  So body i+1 is exactly DH frame i, and the
``tool0`` site (in body n at ``(a_n, 0, d_n)``) is exactly the DH flange
frame of :func:`dlc_ros.robots.dh.link_frames`.

Actuation (DESIGN.md section 3).  One MuJoCo ``velocity`` actuator per joint,
``force = kv (u - qdot)``, ``ctrlrange`` +- the joint's speed limit.  Joint
torques are limited by the joint's ``actuatorfrcrange``, which MuJoCo applies
to the sum of the servo force and the gravity compensation (bodies have
``gravcomp="1"``, joints ``actuatorgravcomp="true"``), as in a real drive
where holding the arm uses part of the motor torque.  Geoms are visual only
(contype/conaffinity 0, no mass).
"""

from collections import namedtuple

import numpy as np

#: One link: mass (kg), centre of mass (3,) m and inertia tensor (ixx, iyy,
#: izz, ixy, ixz, iyz) kg m^2 in the link's body frame (:func:`in_body`),
#: torque limit (N m), servo gain kv (N m s/rad), armature (kg m^2), joint
#: damping (N m s/rad) and the radius (m) of its visual capsule.
Link = namedtuple('Link', 'mass com inertia torque_limit servo_gain armature damping radius')


def rx(alpha):
    """Return the 3x3 rotation about x by alpha."""
    c, s = np.cos(alpha), np.sin(alpha)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def in_body(com, inertia, offset, rotation):
    """
    Return (com, inertia) of a link given in a frame placed in its body.

    The data frame sits at ``offset`` (3,) with ``rotation`` (3, 3) in the
    body frame (e.g. DH frame i is at (a_i, 0, d_i), Rx(alpha_i) in body i).
    """
    pos = np.asarray(offset, dtype=float) + rotation @ np.asarray(com, dtype=float)
    ixx, iyy, izz, ixy, ixz, iyz = inertia
    tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    t = rotation @ tensor @ rotation.T
    return tuple(pos), (t[0, 0], t[1, 1], t[2, 2], t[0, 1], t[0, 2], t[1, 2])


def links(frames, masses, coms, inertias, torque_limits, servo_gains, armature, damping,
          radii):
    """
    Return one :class:`Link` per joint from an arm's published tables.

    ``frames[i]`` = (offset (3,), rotation (3, 3)) of the frame the data of
    link i+1 are given in, placed in its MJCF body (:func:`in_body`); the
    other arguments are per-link sequences (masses of links 1..n).
    """
    out = []
    for i, (offset, rotation) in enumerate(frames):
        com, inertia = in_body(coms[i], inertias[i], offset, rotation)
        out.append(Link(masses[i], com, inertia, torque_limits[i], servo_gains[i],
                        armature[i], damping[i], radii[i]))
    return tuple(out)


def _fmt(values):
    """Format numbers for MJCF attributes (full double precision)."""
    return ' '.join(repr(float(v)) for v in values)


def _quat_rx(alpha):
    """Return the MuJoCo quaternion (w, x, y, z) of Rx(alpha)."""
    return (np.cos(alpha / 2), np.sin(alpha / 2), 0.0, 0.0)


def _body(arm, i, inner):
    """Return link body i+1 (joint i+1) wrapping the bodies further out."""
    table, link = arm['table'], arm['links'][i]
    name = arm['joint_names'][i]
    place = ''
    if i > 0:
        place = (f' pos="{_fmt((table.a[i - 1], 0.0, table.d[i - 1]))}"'
                 f' quat="{_fmt(_quat_rx(table.alpha[i - 1]))}"')
    site = ''
    if i == len(arm['links']) - 1:
        site = (f'<site name="tool0" pos="{_fmt((table.a[i], 0.0, table.d[i]))}" '
                f'quat="{_fmt(_quat_rx(table.alpha[i]))}" size="0.01"/>')
    geom = ''
    if np.hypot(table.a[i], table.d[i]) >= 1e-9:
        geom = (f'<geom type="capsule" size="{link.radius!r}" '
                f'fromto="{_fmt((0.0, 0.0, 0.0, table.a[i], 0.0, table.d[i]))}"/>')
    tau = link.torque_limit
    return (
        f'<body name="{name.replace("_joint", "_link")}"{place} gravcomp="1">'
        f'<inertial pos="{_fmt(link.com)}" mass="{float(link.mass)!r}" '
        f'fullinertia="{_fmt(link.inertia)}"/>'
        f'<joint name="{name}" axis="0 0 1" '
        f'range="{float(arm["lower"][i])!r} {float(arm["upper"][i])!r}" '
        f'armature="{link.armature!r}" damping="{link.damping!r}" '
        f'actuatorfrcrange="{-tau!r} {tau!r}" actuatorgravcomp="true"/>'
        f'{geom}{site}{inner}</body>'
    )


def build(model_name, robot, links, timestep=0.001, gravity=True, base_radius=0.06):
    """
    Return the MJCF (XML string) of the arm.

    :param robot: its RobotDescription (joint names and limits, DH table).
    :param links: one :class:`Link` per joint, inertia in body frames.
    :param timestep: physics time step (s).
    :param gravity: gravity on (-9.81 m/s^2 along base z) when True.
    """
    joint_names, velocity_limits = robot.joint_names, robot.velocity_limits
    arm = {'table': robot.dh, 'links': links, 'joint_names': joint_names,
           'lower': robot.lower, 'upper': robot.upper}
    inner = ''
    for i in reversed(range(len(links))):
        inner = _body(arm, i, inner)
    g = -9.81 if gravity else 0.0
    actuators = ''.join(
        f'<velocity name="{n}_servo" joint="{n}" kv="{links[k].servo_gain!r}" '
        f'ctrlrange="{-float(velocity_limits[k])!r} {float(velocity_limits[k])!r}"/>'
        for k, n in enumerate(joint_names))
    return (
        f'<mujoco model="{model_name}">'
        '<compiler angle="radian" autolimits="true" inertiafromgeom="false"/>'
        f'<option timestep="{timestep!r}" gravity="0 0 {g!r}" '
        'integrator="implicitfast"/>'
        '<default><geom contype="0" conaffinity="0" mass="0" '
        'rgba="0.6 0.65 0.7 1"/></default>'
        '<worldbody>'
        f'<geom name="base_link" type="cylinder" size="{base_radius!r} 0.025" '
        f'pos="0 0 0.025"/>'
        f'{inner}'
        '</worldbody>'
        f'<actuator>{actuators}</actuator>'
        '</mujoco>'
    )
