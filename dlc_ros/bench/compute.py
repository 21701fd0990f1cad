"""
Core suite: compute time of one controller step, for every controller.

Each controller of the roster runs on a kinematic plant of the robot
description (``robot``, default the UR5e; exact DH kinematics, q += dt qdot
of the controlled joints at 2 ms) following a 2 cm circle near home, and
only its ``step`` call is timed (time.perf_counter_ns); the plant, the
reference and the true Jacobian are outside the timed call: the plant
evaluates J(q) before the step and A0 reads it, as the controller node's A0
reads the last /sim/jacobian (the simulator computes it).  ``cpu_`` figures
time the same calls on the thread's CPU clock (time.thread_time_ns), which
a loaded machine inflates less than the wall clock.  The deep
controller is also timed by dlc_ros.bench.core_step (the core's own
micro-benchmark, teacher plant) when that module exists.
"""

import os
import time

import numpy as np

from dlc_ros.bench.metrics import timing_figures
from dlc_ros.bench.roster import build, NAMES
from dlc_ros import robots


def time_controller(name, steps=3000, warmup=200, dt=0.002, log=print, robot='ur5e'):
    """Return timing_figures of ``steps`` timed steps of controller ``name``."""
    arm = robots.get(robot)
    idx = arm.controlled_indices()
    q = np.array(arm.home, dtype=float)
    x0 = arm.tool0_position(q)

    J_now = [arm.position_jacobian(q)[:, idx]]

    def true_jacobian():
        return J_now[0]

    ctrl = build(name, true_jacobian, q, log=log, robot=robot)
    ctrl.reset(x0)
    qdot = np.zeros(len(idx))
    samples, cpu = [], []
    for i in range(warmup + steps):
        t = i * dt
        w = 2.0 * np.pi / 4.0
        x_d = x0 + 0.02 * np.array([np.cos(w * t) - 1.0, np.sin(w * t), 0.0])
        xdot_d = 0.02 * w * np.array([-np.sin(w * t), np.cos(w * t), 0.0])
        x = arm.tool0_position(q)
        J_now[0] = arm.position_jacobian(q)[:, idx]
        c0, t0 = time.thread_time_ns(), time.perf_counter_ns()
        res = ctrl.step(q[idx], qdot, x, x_d, xdot_d, dt, t)
        t1, c1 = time.perf_counter_ns(), time.thread_time_ns()
        if i >= warmup:
            samples.append((t1 - t0) * 1e-9)
            cpu.append((c1 - c0) * 1e-9)
        qdot = res.qdot
        q[idx] += dt * qdot
    out = timing_figures(samples)
    out.update({f'cpu_{k}': v for k, v in timing_figures(cpu).items() if k.endswith('_us')})
    return out


def run(controllers=NAMES, steps=3000, log=print, robot='ur5e'):
    """Return {'controllers': {name: timing}, 'core_step': dict or reason}."""
    out = {'controllers': {}, 'robot': robot}
    for name in controllers:
        out['controllers'][name] = fig = time_controller(name, steps, log=log, robot=robot)
        log(f'  {name:22s} median {fig["median_us"]:7.1f} us, p99 {fig["p99_us"]:7.1f} us '
            f'(CPU median {fig["cpu_median_us"]:6.1f} us); load average '
            f'{os.getloadavg()[0]:.2f}')
    try:
        from dlc_ros.bench import core_step
    except ImportError as exc:
        out['core_step'] = f'not available ({exc})'
    else:
        out['core_step'] = {v: core_step.run(steps=steps, variant=v)
                            for v in ('region', 'tracking')}
    out['loadavg'] = list(os.getloadavg())
    return out
