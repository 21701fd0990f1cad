"""
Pre-training data near home from the MuJoCo arm core (no ROS), Section 4.

The paper pre-trains the network offline on (q, qdot, xdot) collected only
in a region around home.  Here the controlled joints of the robot
description (``robot``; UR5e: the three major joints, Panda: all seven) of
:class:`sim_bridge.sim_core.ArmSim` follow a smooth random reference q_ref
(minimum-jerk moves between random waypoints inside +-box of home, see
:func:`reference`), commanded as qdot = qdot_ref + k (q_ref - q)
(the other joints zero velocity, held at home).  The measured tool0 position x and q are sampled
every control period (500 Hz) and the velocities come from central
differences of the *measured* signals (dlc_ros.core.dataset.dataset_from_time_series),
so nothing here hands the learner the true Jacobian.  A seeded random subset
of the samples (far apart in time, so nearly independent) is the dataset.

Also: :func:`jacobian_errors`, the relative error of J_hat against the
simulator's exact Jacobian at given configurations (evaluation only), and
:func:`lemniscate_configurations`, joint angles on the paper's lemniscate
(moved by the robot's ``experiment_offset``; Newton's method on the DH
kinematics), where that error is reported.
"""

import numpy as np

from dlc_ros import robots
from dlc_ros.core.dataset import dataset_from_time_series, make_dataset
from dlc_ros.trajectory import compose, shapes
from sim_bridge.sim_core import ArmSim

SEGMENT = (0.4, 1.2)  # s, range of the durations of the moves between waypoints
FEEDBACK = 5.0  # 1/s, pulls q back onto q_ref (servo lag, clamping)


def _arm(robot):
    """Return (description, controlled joint indices) of a robot name or description."""
    arm = robots.get(robot) if isinstance(robot, str) else robot
    return arm, arm.controlled_indices()


def full_angles(robot, q):
    """Return the n joint angles: q (m,) on the controlled joints, home elsewhere."""
    arm, idx = _arm(robot)
    full = np.array(arm.home, dtype=float)
    full[idx] = q
    return full


def reference(rng, box, duration, home):
    """
    Return f(t) -> (q_ref (m,), qdot_ref (m,)) of the controlled joints; |q_ref - home| <= box.

    Each joint moves independently through waypoints drawn uniformly in
    [-box, box] around home (the first one is home), each move a
    minimum-jerk profile of random duration in SEGMENT s, so the data cover
    the box evenly and the joint velocities are not correlated.
    """
    m = len(home)
    count = int(duration / SEGMENT[0]) + 2
    points = rng.uniform(-box, box, (m, count + 1))
    points[:, 0] = 0.0
    lengths = rng.uniform(*SEGMENT, (m, count))
    starts = np.concatenate([np.zeros((m, 1)), np.cumsum(lengths, axis=1)], axis=1)

    def f(t):
        q, v = np.zeros(m), np.zeros(m)
        for k in range(m):
            j = min(int(np.searchsorted(starts[k], t, side='right')) - 1, count - 1)
            s = min(max((t - starts[k, j]) / lengths[k, j], 0.0), 1.0)
            step = points[k, j + 1] - points[k, j]
            q[k] = points[k, j] + step * (10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5)
            v[k] = step * (30 * s ** 2 - 60 * s ** 3 + 30 * s ** 4) / lengths[k, j]
        return home + q, v

    return f


def collect(samples=3000, box=0.3, seed=0, duration=None, progress=None,
            robot=robots.DEFAULT_ROBOT):
    """
    Drive the simulator near home and return (Dataset, info dict).

    samples: dataset size S; box: half-width (rad) around the robot's home
    of the controlled joints; duration (s, default 40 ms of motion per sample, at least
    60 s) of the recorded motion at the 500 Hz control period.
    info: duration, period, raw sample count, q range (m, 2) rad, qdot RMS.
    """
    arm, idx = _arm(robot)
    rng = np.random.default_rng(seed)
    duration = max(60.0, 0.04 * samples) if duration is None else float(duration)
    sim = ArmSim(robot=arm)
    dt = sim.control_period
    steps = int(round(duration / dt))
    f = reference(rng, box, duration, arm.home[idx])
    t = np.zeros(steps + 1)
    q = np.zeros((steps + 1, len(idx)))
    x = np.zeros((steps + 1, 3))
    cmd = np.zeros(arm.num_joints)
    for i in range(steps + 1):
        t[i] = sim.time
        q[i] = sim.q[idx]
        x[i] = sim.tool0_position
        qr, vr = f(t[i])
        cmd[idx] = vr + FEEDBACK * (qr - q[i])
        sim.set_velocity_command(cmd)
        sim.step()
        if progress is not None and i % 5000 == 0:
            progress(i / steps)
    series = dataset_from_time_series(t, q, x)
    pool = np.arange(len(series.q))
    idx = np.sort(rng.choice(pool, size=min(samples, len(pool)), replace=False))
    ds = make_dataset(series.q[idx], series.qdot[idx], series.xdot[idx])
    info = {'duration': duration, 'period': dt, 'raw_samples': len(series.q),
            'samples': len(ds.q), 'box': box, 'seed': seed,
            'q_min': ds.q.min(axis=0).tolist(), 'q_max': ds.q.max(axis=0).tolist(),
            'qdot_rms': np.sqrt(np.mean(ds.qdot ** 2, axis=0)).tolist()}
    return ds, info


def true_jacobians(qs, robot=robots.DEFAULT_ROBOT):
    """Return the simulator's exact position Jacobians (K, 3, m) at controlled angles qs."""
    arm, idx = _arm(robot)
    sim = ArmSim(robot=arm)
    out = []
    for q in np.atleast_2d(qs):
        sim.reset(full_angles(arm, q))
        out.append(sim.jacobian()[:, idx])
    return np.array(out)


def jacobian_errors(jacobian_fn, qs, robot=robots.DEFAULT_ROBOT):
    """Return the relative errors ||J_hat - J||_F / ||J||_F (K,) at controlled angles qs (K, m)."""
    qs = np.atleast_2d(qs)
    truth = true_jacobians(qs, robot)
    return np.array([np.linalg.norm(jacobian_fn(q) - J) / np.linalg.norm(J)
                     for q, J in zip(qs, truth)])


def lemniscate_configurations(count=50, iterations=50, robot=robots.DEFAULT_ROBOT):
    """
    Return controlled joint angles (count, m) on one lap of the paper's lemniscate.

    Newton's method on the DH kinematics (least-norm steps for a redundant
    arm), continued along the path from the initial position (itself
    reached from home); the paper's points moved by ``experiment_offset``.
    """
    arm, idx = _arm(robot)
    offset = np.asarray(arm.experiment_offset, dtype=float)
    x_lap, _ = shapes.lemniscate(np.linspace(0.0, shapes.PAPER_PERIOD, count,
                                             endpoint=False), shapes.PAPER_PERIOD, 1,
                                 shapes.PAPER_CENTRE + offset, shapes.PAPER_R1,
                                 shapes.PAPER_R2)
    path = compose.move_plan(arm.tool0_position(arm.home),
                             shapes.PAPER_INITIAL_POSITION + offset, 1.0, rate=20.0).positions
    q = np.array(arm.home, dtype=float)[idx]
    out = []
    for k, target in enumerate(np.concatenate([path, x_lap])):
        for _ in range(iterations):
            full = full_angles(arm, q)
            r = target - arm.tool0_position(full)
            if np.linalg.norm(r) < 1e-10:
                break
            q = q + np.linalg.lstsq(arm.position_jacobian(full)[:, idx], r, rcond=None)[0]
        if k >= len(path):
            out.append(q.copy())
    return np.array(out)
