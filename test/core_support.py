"""
Teacher problem for the learning-core tests (and the baselines' tests).

The true Jacobian is itself a column network of the paper's shape
(teacher); the controller starts from the teacher's weights multiplied by
(1 + perturbation * N(0, 1)).  The plant is kinematic,
x+ = x + dt J_teacher(q) qdot, q+ = q + dt qdot, integrated by explicit
Euler at the control period, with the measured joint velocity equal to the
last command (an ideal velocity servo).
"""

import numpy as np

from dlc_ros.core.network import ColumnNetworks

Q0 = np.array([0.3, -0.8, 1.0])
DT = 0.002


def teacher_network(seed=3):
    """Return the teacher network (m = p = 3, 3-24-24-24-3, sigmoid)."""
    return ColumnNetworks(3, 3, (24, 24, 24), 'sigmoid', seed=seed)


def perturbed_weights(teacher, perturbation, seed=100):
    """Return the teacher's weights scaled elementwise by 1 + perturbation N(0, 1)."""
    rng = np.random.default_rng(seed)
    return {k: w * (1.0 + perturbation * rng.standard_normal(w.shape))
            for k, w in teacher.get_weights().items()}


def lemniscate(t, period, radius=0.05):
    """
    Return (x_d (3,), xdot_d (3,)) of a 3-D lemniscate starting at the origin.

    Same family as the paper's Section 4 trajectory, constant angular rate.
    """
    r1 = np.array([1.0, 0.2, 0.5]) * radius
    r2 = np.array([0.1, 0.5, 1.0]) * radius
    w = 2.0 * np.pi / period
    c, s = np.cos(w * t), np.sin(w * t)
    den = 1.0 + s * s
    f, g = c / den, c * s / den
    df = (-s * den - 2.0 * s * c * c) / den ** 2
    dg = ((c * c - s * s) * den - 2.0 * c * c * s * s) / den ** 2
    return f * r1 + g * r2 - r1, (df * r1 + dg * r2) * w


def closed_loop(controller, jacobian, laps=3, period=8.0, dt=DT, q0=Q0, radius=0.05,
                x_offset=None):
    """
    Run the controller on the kinematic plant along the lemniscate.

    jacobian(q) -> (3, 3) true Jacobian.  Returns a dict with per-lap RMS
    and max of |x - x_d| (m), per-lap RMS of each module's estimated error
    (laps, n-2), the statuses seen and the arrays 'dx' (steps, 3).
    """
    q = np.array(q0, dtype=float)
    x = np.zeros(3) if x_offset is None else np.array(x_offset, dtype=float)
    qdot = np.zeros(3)
    controller.reset(x)
    steps = int(round(laps * period / dt))
    dxs = np.zeros((steps, 3))
    est = []
    statuses = set()
    for i in range(steps):
        t = i * dt
        x_d, xdot_d = lemniscate(t, period, radius)
        res = controller.step(q, qdot, x, x_d, xdot_d, dt, t)
        statuses.add(res.status)
        dxs[i] = x - x_d
        est.append(np.linalg.norm(res.estimated_errors, axis=-1))
        qdot = res.qdot
        x = x + dt * (jacobian(q) @ qdot)
        q = q + dt * qdot
    per = steps // laps
    norms = np.linalg.norm(dxs, axis=1)
    est = np.array(est)
    return dict(
        rms=[float(np.sqrt(np.mean(norms[k * per:(k + 1) * per] ** 2))) for k in range(laps)],
        max=[float(np.max(np.abs(dxs[k * per:(k + 1) * per]))) for k in range(laps)],
        est_rms=np.array([np.sqrt(np.mean(est[k * per:(k + 1) * per] ** 2, axis=0))
                          for k in range(laps)]),
        statuses=statuses, dx=dxs)


def sigma_floor_step(controller_class, joints):
    """
    Return {floor: (change of sigma(J_hat(q)), [layer changed?])} of one eqP1 test step.

    One step of ``controller_class`` (tracking settings, k_s = 0) at zero error
    and zero joint velocity, with ``jacobian_sigma_floor`` 0 and 10 m/rad
    (always below it), on ``joints`` joints: only the sigma floor can move the
    weights (test_core_region_error_limit, test_baselines_tracking_only).
    """
    from dlc_ros.core.config import ControllerConfig
    q = np.array([0.3, -1.2, 1.1, 0.4, -0.6, 0.2, 0.9])[:joints]
    x = np.array([0.1, -0.4, 0.3])
    change = {}
    for floor in (0.0, 10.0):
        cfg = ControllerConfig(variant='tracking', jacobian_sigma_floor=floor, ks=0.0,
                               ksl=0.0, kp_initial=10.0, kp_final=10.0)
        ctrl = controller_class(cfg, num_joints=joints)
        weights = [w.copy() for w in ctrl.network.W]
        sigma = np.linalg.svd(ctrl.jacobian(q), compute_uv=False)
        ctrl.reset(x)
        res = ctrl.step(q, np.zeros(joints), x, x, np.zeros(3), 0.002, 1.0)
        assert res.ok, res.reason
        change[floor] = (np.linalg.svd(ctrl.jacobian(q), compute_uv=False) - sigma,
                         [not np.array_equal(a, b) for a, b in zip(weights, ctrl.network.W)])
    return change
