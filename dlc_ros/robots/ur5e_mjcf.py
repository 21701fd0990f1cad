"""
UR5e MJCF generated from Universal Robots' published DH table and inertias.

The model is built by :func:`dlc_ros.robots.mjcf.build` (frames, servos,
gravity compensation), so the ``tool0`` site is exactly the DH flange frame
of :func:`dlc_ros.robots.ur5e.tool0_pose`.

Inertia.  Masses, centres of mass and inertia tensors of ur_description's
``config/ur5e/physical_parameters.yaml`` (Universal_Robots_ROS2_Description).
That file states the centres of mass as ``model`` values, which are the
numbers of UR's DH article expressed in the DH link frames i (the yaml
re-maps them to the URDF link frames); the inertia tensors are given in the
inertial frame rotated by the yaml's ``rotation`` entries, which coincides
with DH frame i as well.  Both are therefore used here in DH frame i and
transformed into the body frame.

Actuation.  Joint torques are limited to 150 N m (joints 1-3) and 28 N m
(joints 4-6), speeds to pi rad/s.  Armature (reflected rotor inertia) and
joint damping are assumed values (UR does not publish them).
"""

from dlc_ros.robots import mjcf
from dlc_ros.robots.ur5e import A, ALPHA, D, DESCRIPTION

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


def build_mjcf(timestep=0.001, gravity=True):
    """
    Return the UR5e MJCF as an XML string (inertia data given in DH frame i).

    :param timestep: physics time step (s).
    :param gravity: gravity on (-9.81 m/s^2 along base z) when True.
    """
    frames = [((A[i], 0.0, D[i]), mjcf.rx(ALPHA[i])) for i in range(6)]
    links = mjcf.links(frames, MASSES[1:], COMS, INERTIAS, TORQUE_LIMITS, SERVO_GAINS,
                       ARMATURE, DAMPING, _RADII)
    return mjcf.build('ur5e_dh', DESCRIPTION, links, timestep, gravity)
