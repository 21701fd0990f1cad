"""
Core suite: compute time of one controller step, for every controller and both kernels.

Each controller of the roster runs on a kinematic plant of the robot
description (``robot``, default the UR5e; exact DH kinematics, q += dt qdot
of the controlled joints at 2 ms) following a 2 cm circle near home, and
only its ``step`` call is timed (time.perf_counter_ns); the plant, the
reference and the true Jacobian are outside the timed call: the plant
evaluates J(q) before the step and A0 reads it, as the controller node's A0
reads the last /sim/jacobian (the simulator computes it).  ``cpu_`` figures
time the same calls on the thread's CPU clock (time.thread_time_ns), which
a loaded machine inflates less than the wall clock.

Both core kernels (``core_kernel``, dlc_ros.core.compiled_step) are timed in
the same run: a numpy controller and, where the controller has a compiled
step and numba imports, a numba one, each on its own plant, stepped
alternately in one loop (who goes first alternates), so both see the same
load; ``ratio`` is numba / numpy of the medians.  The objects alive after
building the controllers are frozen out of the garbage collector's reach
(gc.freeze), as the nodes do before they spin (dlc_ros.ros.spin): without it
a full collection of numba's and the controllers' objects lands in some
timed steps (a few ms).  The deep controller is
also timed by dlc_ros.bench.core_step (the core's own micro-benchmark,
teacher plant).

References timed in the same loop, right after each numba step (so that
the glue around the kernel shows as a difference and a ratio whatever the
machine's load): ``kernel``, the compiled entry alone (the call the step
makes, on copies of the controller's state: compiled_step.Kernel.probe);
``empty``, an empty numba function called with the same arguments (the
cost of passing them); ``python``, an empty Python function called with
the step's seven arguments.  numba step - kernel is the Python around it.
"""

import gc
import os
import time

import numpy as np

from dlc_ros.bench.metrics import timing_figures
from dlc_ros.bench.roster import build, NAMES
from dlc_ros import robots

#: The kernels timed side by side.
KERNELS = ('numpy', 'numba')


class _Lane:
    """One controller on its own plant (a kinematic arm) with its timing samples."""

    def __init__(self, name, kernel, arm, log, robot):
        self.arm, self.idx = arm, arm.controlled_indices()
        self.q = np.array(arm.home, dtype=float)
        self.x0 = arm.tool0_position(self.q)
        self.J_now = arm.position_jacobian(self.q)[:, self.idx]
        self.ctrl = build(name, lambda: self.J_now, self.q, log=log, robot=robot)
        self.kernel = self.ctrl.select_kernel(kernel)
        self.ctrl.reset(self.x0)
        self.qdot = np.zeros(len(self.idx))
        self.samples, self.cpu, self.refs = [], [], {}

    def step(self, t, dt, keep):
        w = 2.0 * np.pi / 4.0
        x_d = self.x0 + 0.02 * np.array([np.cos(w * t) - 1.0, np.sin(w * t), 0.0])
        xdot_d = 0.02 * w * np.array([-np.sin(w * t), np.cos(w * t), 0.0])
        q, idx = self.q, self.idx
        x = self.arm.tool0_position(q)
        self.J_now = self.arm.position_jacobian(q)[:, idx]
        qc = q[idx]
        c0, t0 = time.thread_time_ns(), time.perf_counter_ns()
        res = self.ctrl.step(qc, self.qdot, x, x_d, xdot_d, dt, t)
        t1, c1 = time.perf_counter_ns(), time.thread_time_ns()
        if keep:
            self.samples.append((t1 - t0) * 1e-9)
            self.cpu.append((c1 - c0) * 1e-9)
        fast = self.ctrl._fast
        if fast is not None and self.kernel == 'numba':
            self._references(fast, (qc, self.qdot, x, x_d, xdot_d, dt, t), keep)
        self.qdot = res.qdot
        q[idx] += dt * self.qdot

    def _references(self, fast, step_args, keep):
        entry, args = fast.probe(*step_args)
        empty = _empty_numba()
        t0 = time.perf_counter_ns()
        entry(*args)
        t1 = time.perf_counter_ns()
        empty(*args)
        t2 = time.perf_counter_ns()
        _empty_python(*step_args)
        t3 = time.perf_counter_ns()
        if keep:
            for key, ns in (('kernel', t1 - t0), ('empty', t2 - t1), ('python', t3 - t2)):
                self.refs.setdefault(key, []).append(ns * 1e-9)

    def figures(self):
        out = timing_figures(self.samples)
        out.update({f'cpu_{k}': v for k, v in timing_figures(self.cpu).items()
                    if k.endswith('_us')})
        for key, samples in self.refs.items():
            out[f'{key}_median_us'] = timing_figures(samples)['median_us']
        out['kernel'] = self.kernel
        fast = self.ctrl._fast
        out['fallback_steps'] = fast.fallbacks if fast is not None else None
        return out


def _empty_python(*args):
    return None


_EMPTY = []


def _empty_numba():
    """Return an empty numba function (compiled per argument types on its first calls)."""
    if not _EMPTY:
        from numba import njit
        _EMPTY.append(njit(_empty_python))
    return _EMPTY[0]


def time_controller(name, steps=3000, warmup=200, dt=0.002, log=print, robot='ur5e',
                    kernels=KERNELS):
    """
    Return {kernel: timing_figures} of ``steps`` timed steps of controller ``name``.

    A kernel the controller does not have (no compiled step, or numba
    missing) is left out; every lane is built, and warmed up, before the loop.
    """
    arm = robots.get(robot)
    lanes = []
    for kernel in kernels:
        lane = _Lane(name, 'auto' if kernel == 'numba' else kernel, arm, log, robot)
        if lane.kernel == kernel:
            lanes.append(lane)
    gc.collect()                      # as the nodes do before spinning (ros/spin.py)
    gc.freeze()
    try:
        for i in range(warmup + steps):
            order = lanes if i % 2 == 0 else lanes[::-1]
            for lane in order:
                lane.step(i * dt, dt, i >= warmup)
    finally:
        gc.unfreeze()
    return {lane.kernel: lane.figures() for lane in lanes}


def run(controllers=NAMES, steps=3000, log=print, robot='ur5e'):
    """Return {'controllers': {name: {kernel: timing}}, 'core_step': dict or reason, ...}."""
    out = {'controllers': {}, 'robot': robot}
    for name in controllers:
        out['controllers'][name] = figs = time_controller(name, steps, log=log, robot=robot)
        load = os.getloadavg()[0]
        for kernel, fig in figs.items():
            log(f'  {name:22s} {kernel:5s} median {fig["median_us"]:7.1f} us, p99 '
                f'{fig["p99_us"]:7.1f} us (CPU median {fig["cpu_median_us"]:6.1f} us); '
                f'load average {load:.2f}')
            if 'kernel_median_us' in fig:
                log(f'  {"":22s}       references in the same loop (medians): the kernel call '
                    f'alone {fig["kernel_median_us"]:.1f} us, an empty numba call with its '
                    f'arguments {fig["empty_median_us"]:.2f} us, an empty Python call '
                    f'{fig["python_median_us"]:.2f} us; Python around the kernel '
                    f'{fig["median_us"] - fig["kernel_median_us"]:.1f} us')
    try:
        from dlc_ros.bench import core_step
    except ImportError as exc:
        out['core_step'] = f'not available ({exc})'
    else:
        out['core_step'] = {v: core_step.run_kernels(steps=steps, variant=v, log=log)
                            for v in ('region', 'tracking')}
    out['loadavg'] = list(os.getloadavg())
    return out
