"""
UR5e kinematic plant for the baseline tests (with core_support's loop).

The plant is the true UR5e position kinematics of the three major joints
with the wrists held at the home angles: J(q) (3, 3) from
dlc_ros.robots.ur5e, integrated by core_support.closed_loop as
x+ = x + dt J(q) qdot at 2 ms.  Q0 of core_support (far from home) is the
test region; HOME_Q3 is the "pre-training" region.
"""

import numpy as np

from dlc_ros.robots import ur5e as kin

HOME_Q3 = kin.HOME_Q[:3].copy()
WRISTS = kin.HOME_Q[3:].copy()


def ur5e_jacobian(q):
    """Return the true 3x3 position Jacobian of the major joints at q (3,)."""
    return kin.position_jacobian(np.concatenate([q, WRISTS]))[:, :3]


def home_dataset(n=2000, spread=0.3, seed=1):
    """Return (q, qdot, xdot) samples (n, 3) near home (exact kinematics)."""
    rng = np.random.default_rng(seed)
    q = HOME_Q3 + rng.uniform(-spread, spread, (n, 3))
    qdot = rng.normal(size=(n, 3))
    xdot = np.einsum('kij,kj->ki', np.array([ur5e_jacobian(v) for v in q]), qdot)
    return q, qdot, xdot


class Recorder:
    """Wrap a controller; keep a copy of ``attr`` before every step."""

    def __init__(self, controller, attr):
        self.controller = controller
        self.attr = attr
        self.history = []

    def reset(self, x):
        """Forward reset."""
        self.controller.reset(x)

    def step(self, *args):
        """Record the attribute, then forward the step."""
        self.history.append(np.array(getattr(self.controller, self.attr), dtype=float))
        return self.controller.step(*args)
