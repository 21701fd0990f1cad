"""
Tracking suite: every controller closed loop on the MuJoCo arm, in-process.

No ROS: :class:`sim_bridge.sim_core.ArmSim` and the controller run in
lockstep at 500 Hz (one sim step per control step, as the sim node's
lockstep mode does).  The arm is a robot description (``robot``, default the
UR5e).  Each control step reads q, qdot of its controlled joints (UR5e: the
three major ones) and the measured tool0 position, calls ``controller.step``
and holds the command (the other joints zero) for one period.  A controller in ERROR commands
zero (as the node would); a run whose |dx| exceeds ``ABORT_ERROR`` is
stopped and reported as diverged.

Trajectories (DESIGN.md section 5, dlc_ros.trajectory.compose):

- ``lemniscate``: from home, a minimum-jerk move to the paper's initial
  position x = [-0.407, -0.300, 0.194] m (8 s), the approach to the
  lemniscate start c + r1 (5 s), then ``laps`` laps of T = 20 s;
- ``circle``: from home, a 5 s approach, then ``laps`` laps of a circle of
  radius 0.1 m about [-0.30, -0.45, 0.30] m in a tilted plane, T = 10 s;
- ``lissajous``: from home, a 5 s approach, then ``laps`` laps of a 1:2
  Lissajous figure-eight (+-0.08 m along [0.8, 0.6, 0], +-0.05 m vertical)
  about [0.15, -0.45, 0.15] m, T = 12 s: a third part of the workspace,
  away from home, the lemniscate and the circle;
- ``lemniscate_direct``: as the paper's region experiment: from home the
  8 s move to the initial position (learning on), then the laps start at
  once with x_d(0) = c + r1 0.24 m away (no approach segment);
- ``lemniscate_from_initial``: the paper's region experiment as it reads:
  the arm starts at rest *at* the initial position (joint angles by
  :func:`initial_configuration`), the laps start at t = 0 with x_d(0) 0.24 m
  away: no move, no approach, and no learning before the first lap (the
  pre-trained network, fitted near home 0.78 m away, extrapolates there:
  |J_hat - J| / |J| = 1.03 at the start).  Both ramp clocks coincide.

Another arm than the UR5e runs the two lemniscate kinds with the paper's
points moved by its ``experiment_offset`` (as ``experiment --robot``); the
circle and the Lissajous figure are placed for the UR5e's workspace only.

The k_p ramp clock (``kp_ramp_start``): ``plan`` (default here) starts it
with the trajectory (at home); ``lemniscate`` (the paper's t / T read on the
clock of the shape, the experiment's default) starts the ramp when the
first lap starts (kp_ramp_start_time = shape start; before it, on the moves
the paper does not have, k_p = the config's kp_before_ramp, kp_final in the
experiment's settings).  The benchmark keeps ``plan``: on its faster quick
laps (T = 8 s against the 20 s ramp) under a late camera pose, region
control starting a lap at k_0 lost the path (docs/gains.md 0a).
"""

import time

import numpy as np

from dlc_ros import robots
from dlc_ros.bench import conditions
from dlc_ros.bench.metrics import tracking_metrics
from dlc_ros.bench.roster import build, NAMES
from dlc_ros.core.pose_matching import PoseMatcher
from dlc_ros.trajectory import compose, shapes
from sim_bridge.sim_core import ArmSim

RATE = 500.0
ABORT_ERROR = 0.3

CIRCLE = dict(centre=(-0.30, -0.45, 0.30), radius=0.1, normal=(0.3, 0.2, 1.0), period=10.0)
LISSAJOUS = dict(centre=(0.15, -0.45, 0.15), a=0.08, u=(0.8, 0.6, 0.0), b=0.05,
                 v=(0.0, 0.0, 1.0), period=12.0)
#: Trajectory kinds of make_plan.
KINDS = ('lemniscate', 'circle', 'lissajous', 'lemniscate_direct', 'lemniscate_from_initial')
#: Kinds whose arm starts at the paper's initial position, not at home.
STARTS_AT_INITIAL = ('lemniscate_from_initial',)
KP_RAMP_STARTS = ('plan', 'lemniscate')
#: The benchmark's ramp clock (docs/gains.md 0a: why not the paper's ``lemniscate`` here).
DEFAULT_KP_RAMP_START = 'plan'


def lissajous(t, period, laps, centre, a, u, b, v):
    """Return (x (K, 3), xdot (K, 3)) of the 1:2 Lissajous figure at times t (K,)."""
    t = np.clip(np.atleast_1d(np.asarray(t, float)), 0.0, period * laps)
    w = 2.0 * np.pi / period
    u, v = np.asarray(u, float), np.asarray(v, float)
    x = np.asarray(centre, float) + np.outer(a * np.sin(w * t), u) \
        + np.outer(b * np.sin(2.0 * w * t), v)
    xdot = np.outer(a * w * np.cos(w * t), u) + np.outer(2.0 * b * w * np.cos(2.0 * w * t), v)
    return x, xdot


def initial_configuration(arm, x, q_start=None, steps=100, iterations=20):
    """
    Return joint angles (n,) of ``arm`` with tool0 at x (3,), reached from q_start (home).

    Damped Gauss-Newton on the controlled joints along the straight line from
    tool0(q_start) to x in ``steps`` steps (continuation), so the solution is on the
    branch a Cartesian move from q_start reaches (the other joints keep their
    angles).
    """
    q = np.array(arm.home if q_start is None else q_start, dtype=float)
    idx = arm.controlled_indices()
    x, x0 = np.asarray(x, dtype=float), arm.tool0_position(q)
    for s in np.linspace(0.0, 1.0, steps + 1)[1:]:
        goal = x0 + s * (x - x0)
        for _ in range(iterations):
            e = goal - arm.tool0_position(q)
            if not np.linalg.norm(e) > 1e-12:
                break
            J = arm.position_jacobian(q)[:, idx]
            q[idx] += np.linalg.solve(J.T @ J + 1e-9 * np.eye(len(idx)), J.T @ e)
    return q


def start_joints(kind, arm):
    """Return the arm's start joint angles (n,) for trajectory ``kind`` (home for most)."""
    if kind in STARTS_AT_INITIAL:
        return initial_configuration(
            arm, shapes.PAPER_INITIAL_POSITION + np.asarray(arm.experiment_offset, float))
    return np.array(arm.home, dtype=float)


def make_plan(kind, home_x, laps=3, lap_period=None, offset=(0.0, 0.0, 0.0)):
    """
    Return (Plan, lap_period) of trajectory ``kind`` starting at home_x (3,).

    offset (3,) m: a robot's ``experiment_offset``, moving the paper's points
    (lemniscate kinds only; the others refuse a non-zero one).
    """
    offset = np.asarray(offset, dtype=float)
    if np.any(offset) and not kind.startswith('lemniscate'):
        raise ValueError(f'trajectory {kind!r} is placed for the UR5e workspace only; '
                         'use lemniscate or lemniscate_direct with another robot')
    if kind == 'lemniscate':
        period = lap_period or shapes.PAPER_PERIOD
        plan = compose.lemniscate_plan(period=period, laps=laps, rate=RATE,
                                       centre=shapes.PAPER_CENTRE + offset,
                                       initial_position=shapes.PAPER_INITIAL_POSITION + offset,
                                       start_position=home_x, start_duration=8.0,
                                       approach_duration=5.0)
        return plan, period
    if kind == 'circle':
        period = lap_period or CIRCLE['period']
        plan = compose.circle_plan(CIRCLE['centre'], CIRCLE['radius'], CIRCLE['normal'],
                                   period=period, laps=laps, rate=RATE,
                                   start_position=home_x, approach_duration=5.0)
        return plan, period
    if kind == 'lissajous':
        period = lap_period or LISSAJOUS['period']
        g = {k: val for k, val in LISSAJOUS.items() if k != 'period'}
        first, _ = lissajous([0.0], period, laps, **g)
        return compose.plan([(period * laps, lambda t: lissajous(t, period, laps, **g))],
                            RATE, [np.asarray(home_x, float), first[0]], [5.0]), period
    if kind == 'lemniscate_direct':
        period = lap_period or shapes.PAPER_PERIOD

        def lap_fn(t):
            return shapes.lemniscate(t, period, laps, shapes.PAPER_CENTRE + offset)
        # the move ends at the initial position; x_d then jumps to c + r1 (0.24 m)
        return compose.plan([(period * laps, lap_fn)], RATE,
                            [np.asarray(home_x, float),
                             shapes.PAPER_INITIAL_POSITION + offset], [8.0]), period
    if kind == 'lemniscate_from_initial':
        period = lap_period or shapes.PAPER_PERIOD
        # the arm is at the initial position (start_joints); the laps start at t = 0
        return compose.lemniscate_plan(period=period, laps=laps, rate=RATE,
                                       centre=shapes.PAPER_CENTRE + offset), period
    raise ValueError(f'unknown trajectory {kind!r}; choose from {list(KINDS)}')


def run_one(name, kind, laps=3, lap_period=None, log=print, deep_overrides=None,
            condition='ideal', seed=0, kp_ramp_start=DEFAULT_KP_RAMP_START, prior=None,
            robot='ur5e'):
    """
    Run controller ``name`` on trajectory ``kind``; return a dict of figures.

    ``condition`` (dlc_ros.bench.conditions) sets the sensor model, the tool
    grasped at the start of lap 2 and the pose input: synchronous (the pose of
    this period, as the node's sync_pose) or matched by stamp
    (dlc_ros.core.pose_matching, as the node's pose_matching: the step runs on
    the joint state of the pose's stamp, the command is held in between).
    ``seed`` seeds the sensor noise and the controllers' priors (roster.build).
    ``kp_ramp_start``: see the module docstring; ``prior``: pre-training
    settings of the deep networks (roster.build).
    The figures use the true position of the controlled point (the tool tip).
    ``robot``: the arm (dlc_ros.robots; see the module docstring).
    """
    if kp_ramp_start not in KP_RAMP_STARTS:
        raise ValueError(f'kp_ramp_start {kp_ramp_start!r}: choose from {list(KP_RAMP_STARTS)}')
    cond = conditions.get(condition)
    dt = 1.0 / RATE
    arm = robots.get(robot)
    sim = ArmSim(start_joints(kind, arm), control_period=dt, seed=seed, robot=arm,
                 **cond.sensor)
    idx = sim.robot.controlled_indices()
    plan, period = make_plan(kind, sim.true_point_position, laps, lap_period,
                             sim.robot.experiment_offset)
    overrides = dict(deep_overrides or {})
    overrides['kp_ramp_start_time'] = plan.shape_start if kp_ramp_start == 'lemniscate' else 0.0
    ctrl = build(name, lambda: sim.jacobian()[:, idx], sim.q, log=log,
                 deep_overrides=overrides, seed=seed, prior=prior, robot=robot,
                 pose_noise_std=cond.sensor.get('pose_noise_std', 0.0))
    steps = len(plan.times)
    tool_step = None
    if cond.tool is not None:
        tool_step = int(round((plan.shape_start + (conditions.TOOL_LAP - 1) * period) / dt))
    matcher = PoseMatcher() if cond.pose_matching else None
    err = np.full((steps, 3), np.nan)
    qd = np.zeros((steps, len(idx)))
    qc = np.zeros((steps, len(idx)))        # the command sent at each step (held ones too)
    damped = np.zeros(steps, bool)
    scaled = np.zeros(steps, bool)
    errors, first_error, diverged, held = 0, '', False, 0
    cmd = np.zeros(sim.num_joints)
    ctrl.reset(sim.tool0_position)
    wall = time.perf_counter()
    for i in range(steps):
        if i == tool_step:
            sim.set_sensor(tool_offset=cond.tool)
        q, qdot = sim.measured_q, sim.qdot
        if matcher is None:
            res = ctrl.step(q[idx], qdot[idx], sim.tool0_position, plan.positions[i],
                            plan.velocities[i], dt, plan.times[i])
        else:
            res = _matched_step(ctrl, matcher, i * dt, q[idx], qdot[idx], plan, i, dt)
            for sample in sim.pose_samples:  # after the joint state, as the node sees them
                matcher.add_pose(sample.stamp_step * dt, sample.position)
        err[i] = sim.true_point_position - plan.positions[i]
        qd[i] = qdot[idx]
        if res is None:
            held += 1
        else:
            damped[i], scaled[i] = res.damped, res.velocity_scaled
            if not res.ok:
                errors += 1
                first_error = first_error or f't={plan.times[i]:.3f}s: {res.reason}'
            cmd[idx] = res.qdot
        qc[i] = cmd[idx]
        sim.set_velocity_command(cmd)
        sim.step()
        if not np.linalg.norm(err[i]) < ABORT_ERROR:
            diverged = True
            break
    wall = time.perf_counter() - wall
    n = i + 1
    out = tracking_metrics(plan.times[:n], err[:n], qd[:n], damped[:n], scaled[:n],
                           plan.shape_start, period, laps, command=qc[:n])
    if diverged:
        out['last_lap_rms_mm'] = out['last_lap_max_mm'] = None
    out.update(controller=name, trajectory=kind, condition=condition, seed=seed, laps=laps,
               robot=sim.robot.name,
               kp_ramp_start=kp_ramp_start, prior=prior or {},
               lap_period_s=period, steps=n, held_steps=held, error_steps=errors,
               first_error=first_error, diverged=diverged, wall_s=wall,
               sim_rtf=plan.times[n - 1] / wall if wall > 0 else None)
    return out


def _matched_step(ctrl, matcher, t, q, qdot, plan, i, dt):
    """Step ``ctrl`` on a pose matched by stamp, or return None (command held)."""
    m = matcher.add_joint_state(t, q, qdot)
    if m is None:
        return None
    if m.dt is None:
        ctrl.reset(m.x)  # a new chain: observers start at the measurement
    k = min(int(round(m.t / dt)), len(plan.times) - 1)
    # error at the pose's stamp, feedforward now (dlc_ros.core.pose_matching)
    return ctrl.step(m.q, m.qdot, m.x, plan.positions[k], plan.velocities[i], m.dt or dt,
                     plan.times[i])


def run(controllers=NAMES, trajectories=('lemniscate', 'circle'), laps=3, quick=False,
        log=print, deep_overrides=None, kp_ramp_start=DEFAULT_KP_RAMP_START, robot='ur5e'):
    """Run every controller on every trajectory; return a list of result dicts."""
    rows = []
    for kind in trajectories:
        period = None
        if quick:
            period = 8.0 if kind.startswith('lemniscate') else 5.0
        for name in controllers:
            row = run_one(name, kind, laps=laps, lap_period=period, log=log,
                          deep_overrides=deep_overrides, kp_ramp_start=kp_ramp_start,
                          robot=robot)
            log(f'  {kind:10s} {name:22s} last-lap rms {_fmt(row["last_lap_rms_mm"])} mm, '
                f'max {_fmt(row["last_lap_max_mm"])} mm; rms per lap '
                f'{", ".join(_fmt(v) for v in row["lap_rms_mm"])} mm; command change per '
                f'step rms {_fmt(row["last_lap_cmd_change_rms"], 4)} / max '
                f'{_fmt(row["last_lap_cmd_change_max"], 4)} rad/s '
                f'({row["wall_s"]:.1f} s wall)')
            rows.append(row)
    return rows


def _fmt(v, digits=3):
    return 'n/a' if v is None else f'{v:.{digits}f}'
