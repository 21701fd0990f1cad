"""
Tracking suite: every controller closed loop on the MuJoCo UR5e, in-process.

No ROS: :class:`sim_bridge.sim_core.ArmSim` and the controller run in
lockstep at 500 Hz (one sim step per control step, as the sim node's
lockstep mode does).  Each control step reads q, qdot of the three major
joints and the measured tool0 position, calls ``controller.step`` and holds
the command (wrists zero) for one period.  A controller in ERROR commands
zero (as the node would); a run whose |dx| exceeds ``ABORT_ERROR`` is
stopped and reported as diverged.

Trajectories (DESIGN.md section 5, dlc_ros.trajectory.compose):

- ``lemniscate``: from home, a minimum-jerk move to the paper's initial
  position x = [-0.407, -0.300, 0.194] m (8 s), the approach to the
  lemniscate start c + r1 (5 s), then ``laps`` laps of T = 20 s;
- ``circle``: from home, a 5 s approach, then ``laps`` laps of a circle of
  radius 0.1 m about [-0.30, -0.45, 0.30] m in a tilted plane, T = 10 s.

The k_p ramp clock t starts with the trajectory (at home).
"""

import time

import numpy as np

from dlc_ros.bench.metrics import tracking_metrics
from dlc_ros.bench.roster import build, NAMES
from dlc_ros.trajectory import compose, shapes
from sim_bridge.sim_core import ArmSim

RATE = 500.0
ABORT_ERROR = 0.3

CIRCLE = dict(centre=(-0.30, -0.45, 0.30), radius=0.1, normal=(0.3, 0.2, 1.0), period=10.0)


def make_plan(kind, home_x, laps=3, lap_period=None):
    """Return (Plan, lap_period) of trajectory ``kind`` starting at home_x (3,)."""
    if kind == 'lemniscate':
        period = lap_period or shapes.PAPER_PERIOD
        plan = compose.lemniscate_plan(period=period, laps=laps, rate=RATE,
                                       initial_position=shapes.PAPER_INITIAL_POSITION,
                                       start_position=home_x, start_duration=8.0,
                                       approach_duration=5.0)
        return plan, period
    if kind == 'circle':
        period = lap_period or CIRCLE['period']
        plan = compose.circle_plan(CIRCLE['centre'], CIRCLE['radius'], CIRCLE['normal'],
                                   period=period, laps=laps, rate=RATE,
                                   start_position=home_x, approach_duration=5.0)
        return plan, period
    raise ValueError(f'unknown trajectory {kind!r}; choose lemniscate or circle')


def run_one(name, kind, laps=3, lap_period=None, log=print, deep_overrides=None):
    """Run controller ``name`` on trajectory ``kind``; return a dict of figures."""
    sim = ArmSim(control_period=1.0 / RATE)
    ctrl = build(name, lambda: sim.jacobian()[:, :3], sim.q, log=log,
                 deep_overrides=deep_overrides)
    plan, period = make_plan(kind, sim.tool0_position, laps, lap_period)
    dt = 1.0 / RATE
    steps = len(plan.times)
    err = np.full((steps, 3), np.nan)
    qd = np.zeros((steps, 3))
    damped = np.zeros(steps, bool)
    scaled = np.zeros(steps, bool)
    errors, first_error, diverged = 0, '', False
    cmd = np.zeros(6)
    ctrl.reset(sim.tool0_position)
    wall = time.perf_counter()
    for i in range(steps):
        q, qdot, x = sim.q, sim.qdot, sim.tool0_position
        res = ctrl.step(q[:3], qdot[:3], x, plan.positions[i], plan.velocities[i], dt,
                        plan.times[i])
        err[i] = x - plan.positions[i]
        qd[i] = qdot[:3]
        damped[i], scaled[i] = res.damped, res.velocity_scaled
        if not res.ok:
            errors += 1
            first_error = first_error or f't={plan.times[i]:.3f}s: {res.reason}'
        cmd[:3] = res.qdot
        sim.set_velocity_command(cmd)
        sim.step()
        if not np.linalg.norm(err[i]) < ABORT_ERROR:
            diverged = True
            break
    wall = time.perf_counter() - wall
    n = i + 1
    out = tracking_metrics(plan.times[:n], err[:n], qd[:n], damped[:n], scaled[:n],
                           plan.shape_start, period, laps)
    if diverged:
        out['last_lap_rms_mm'] = out['last_lap_max_mm'] = None
    out.update(controller=name, trajectory=kind, laps=laps, lap_period_s=period,
               steps=n, error_steps=errors, first_error=first_error, diverged=diverged,
               wall_s=wall, sim_rtf=plan.times[n - 1] / wall if wall > 0 else None)
    return out


def run(controllers=NAMES, trajectories=('lemniscate', 'circle'), laps=3, quick=False,
        log=print, deep_overrides=None):
    """Run every controller on every trajectory; return a list of result dicts."""
    rows = []
    for kind in trajectories:
        period = None
        if quick:
            period = 8.0 if kind == 'lemniscate' else 5.0
        for name in controllers:
            row = run_one(name, kind, laps=laps, lap_period=period, log=log,
                          deep_overrides=deep_overrides)
            log(f'  {kind:10s} {name:22s} last-lap rms {_fmt(row["last_lap_rms_mm"])} mm, '
                f'max {_fmt(row["last_lap_max_mm"])} mm ({row["wall_s"]:.1f} s wall)')
            rows.append(row)
    return rows


def _fmt(v):
    return 'n/a' if v is None else f'{v:.3f}'
