"""
Franka Emika Panda MJCF from the published kinematics and identified inertias.

The model is built by :func:`dlc_ros.robots.mjcf.build`, so ``tool0`` is the
DH flange of :mod:`dlc_ros.robots.panda`.

Inertia.  Masses, centres of mass and inertia tensors identified by Gaz,
Cognetti, Oliva, Robuffo Giordano and De Luca, "Dynamic identification of
the Franka Emika Panda robot with retrieval of feasible parameters using
penalty-based optimization", IEEE RA-L 4(4), 2019 (their Table of feasible
parameters), given in Franka's link frames i.  Link frame i is Franka's
modified-DH frame i, which sits at ``(0, 0, d_i)`` (modified d) in MJCF body
i with the same orientation, so the data are moved by that offset only.

Actuation.  Torques limited to 87 N m (joints 1-4) and 12 N m (5-7), speeds
to 2.175 / 2.61 rad/s (data sheet).  Armature (reflected rotor inertia),
joint damping and the velocity-servo gains are assumed values (Franka does
not publish them), chosen as for the UR5e: servo time constants of a few
milliseconds with kv * timestep / M_jj of about 1 or less at a 1 ms step.
"""

from dlc_ros.robots import mjcf
from dlc_ros.robots.panda import CRAIG_D, DESCRIPTION, TORQUE_LIMITS

#: Link masses (kg) of links 1..7 (Gaz et al. 2019).
MASSES = (4.970684, 0.646926, 3.228604, 3.587895, 1.225946, 1.666555, 0.735522)

#: Centres of mass (m) of links 1..7 in Franka's link frames.
COMS = (
    (3.875e-03, 2.081e-03, -4.762e-02),
    (-3.141e-03, -2.872e-02, 3.495e-03),
    (2.7518e-02, 3.9252e-02, -6.6502e-02),
    (-5.317e-02, 1.04419e-01, 2.7454e-02),
    (-1.1953e-02, 4.1065e-02, -3.8437e-02),
    (6.0149e-02, -1.4117e-02, -1.0517e-02),
    (1.0517e-02, -4.252e-03, 6.1597e-02),
)

#: Inertia tensors (kg m^2) of links 1..7 about their centres of mass, in the
#: link frames: ixx, iyy, izz, ixy, ixz, iyz.
INERTIAS = (
    (7.0337e-01, 7.0661e-01, 9.1170e-03, -1.3900e-04, 6.7720e-03, 1.9169e-02),
    (7.9620e-03, 2.8110e-02, 2.5995e-02, -3.9250e-03, 1.0254e-02, 7.0400e-04),
    (3.7242e-02, 3.6155e-02, 1.0830e-02, -4.7610e-03, -1.1396e-02, -1.2805e-02),
    (2.5853e-02, 1.9552e-02, 2.8323e-02, 7.7960e-03, -1.3320e-03, 8.6410e-03),
    (3.5549e-02, 2.9474e-02, 8.6270e-03, -2.1170e-03, -4.0370e-03, 2.2900e-04),
    (1.9640e-03, 4.3540e-03, 5.4330e-03, 1.0900e-04, -1.1580e-03, 3.4100e-04),
    (1.2516e-02, 1.0027e-02, 4.8150e-03, -4.2800e-04, -1.1960e-03, -7.4100e-04),
)

#: Velocity-servo gains kv (N m s/rad), assumed.
SERVO_GAINS = (600.0, 600.0, 300.0, 300.0, 40.0, 30.0, 20.0)
#: Assumed reflected rotor inertia (kg m^2) and viscous damping (N m s/rad).
ARMATURE = (0.1, 0.1, 0.05, 0.05, 0.02, 0.02, 0.02)
DAMPING = (0.1, 0.1, 0.1, 0.1, 0.01, 0.01, 0.01)

#: Radii (m) of the visual capsules of links 1..7.
_RADII = (0.06, 0.06, 0.055, 0.055, 0.05, 0.045, 0.04)


def build_mjcf(timestep=0.001, gravity=True):
    """
    Return the Panda MJCF as an XML string (inertia data given in Franka's link frames).

    :param timestep: physics time step (s).
    :param gravity: gravity on (-9.81 m/s^2 along base z) when True.
    """
    frames = [((0.0, 0.0, d), mjcf.rx(0.0)) for d in CRAIG_D]
    links = mjcf.links(frames, MASSES, COMS, INERTIAS, TORQUE_LIMITS, SERVO_GAINS, ARMATURE,
                       DAMPING, _RADII)
    return mjcf.build('panda_dh', DESCRIPTION, links, timestep, gravity)
