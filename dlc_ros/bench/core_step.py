"""
Micro-benchmark: one control + learning step of the paper's network.

Times DeepJacobianController.step (m = 3, 3-24-24-24-3 sigmoid, n = 4, two
estimated-error modules, learning on) inside a closed loop on a kinematic
plant whose Jacobian is another network of the same shape, so the observer
solve and the update laws see realistic, changing errors.  Only the step is
timed (time.perf_counter_ns around each call).  Issue 16's targets for
``benchmark core`` (bench.compute, the UR5e plant): deep_tracking median <= 40 us,
p99 <= 100 us, the oracle A0 <= 15 us.  Both core kernels (``core_kernel``
numpy and, where numba imports, numba) are timed one after the other in the
same run, with the ratio numba / numpy and the load average.
"""

import argparse
import os
import sys
import time

import numpy as np

from dlc_ros.cli import parse
from dlc_ros.core.config import ControllerConfig
from dlc_ros.core.controller import DeepJacobianController
from dlc_ros.core.network import ColumnNetworks


def run(steps=5000, seed=0, variant='region', warmup=200, dt=0.002, kernel='auto'):
    """
    Return timing of ``steps`` controller steps (after ``warmup`` untimed ones).

    Keys: median_us, p99_us, mean_us, max_us, cpu_median_us (thread CPU
    time), steps, variant, network, kernel (the core_kernel that ran),
    final_error_mm (|x - x_d| at the end, a sanity check that the loop ran),
    ref_svd_us (median time of one 3x3 numpy SVD, to judge machine load).
    """
    cfg = ControllerConfig(variant=variant, init_seed=seed, kp_ramp_duration=2.0,
                           core_kernel=kernel)
    if variant == 'tracking':
        cfg = ControllerConfig.tracking(init_seed=seed, core_kernel=kernel)
    ctrl = DeepJacobianController(cfg)
    plant = ColumnNetworks(3, 3, cfg.hidden_sizes, seed=seed + 1)
    rng = np.random.default_rng(seed)
    ctrl.network.set_weights({k: w * (1.0 + 0.2 * rng.standard_normal(w.shape))
                              for k, w in plant.get_weights().items()})
    q, qdot, x = np.array([0.3, -0.8, 1.0]), np.zeros(3), np.zeros(3)
    ctrl.reset(x)
    times, cpu = np.empty(steps), np.empty(steps)
    for i in range(warmup + steps):
        t = i * dt
        w = 2.0 * np.pi / 8.0
        x_d = 0.03 * np.array([np.sin(w * t), np.sin(2 * w * t), 0.5 * np.sin(w * t)])
        xdot_d = 0.03 * w * np.array([np.cos(w * t), 2 * np.cos(2 * w * t),
                                      0.5 * np.cos(w * t)])
        c0, t0 = time.thread_time_ns(), time.perf_counter_ns()
        res = ctrl.step(q, qdot, x, x_d, xdot_d, dt, t)
        t1, c1 = time.perf_counter_ns(), time.thread_time_ns()
        if i >= warmup:
            times[i - warmup] = (t1 - t0) * 1e-3
            cpu[i - warmup] = (c1 - c0) * 1e-3
        qdot = res.qdot
        x = x + dt * (plant.jacobian(q) @ qdot)
        q = q + dt * qdot
    ref = np.empty(200)
    J = plant.jacobian(q)
    for i in range(len(ref)):
        t0 = time.perf_counter_ns()
        np.linalg.svd(J)
        ref[i] = (time.perf_counter_ns() - t0) * 1e-3
    return dict(median_us=float(np.median(times)), p99_us=float(np.percentile(times, 99)),
                mean_us=float(np.mean(times)), max_us=float(np.max(times)),
                cpu_median_us=float(np.median(cpu)), cpu_p99_us=float(np.percentile(cpu, 99)),
                steps=int(steps), kernel=ctrl.core_kernel,
                variant=variant, network='3-' + '-'.join(map(str, cfg.hidden_sizes)) + '-3',
                final_error_mm=float(np.linalg.norm(x - x_d) * 1e3),
                ref_svd_us=float(np.median(ref)))


def run_kernels(steps=5000, seed=0, variant='region', log=print):
    """Return {kernel: run(...)} of the numpy kernel and, where it runs, the numba one."""
    out = {'numpy': run(steps=steps, seed=seed, variant=variant, kernel='numpy')}
    fast = run(steps=steps, seed=seed, variant=variant, kernel='auto')
    if fast['kernel'] == 'numba':
        out['numba'] = fast
    for kernel, r in out.items():
        log(f'  core_step.run ({variant}) {kernel:5s} median {r["median_us"]:7.1f} us, p99 '
            f'{r["p99_us"]:7.1f} us (CPU median {r["cpu_median_us"]:6.1f} us); load average '
            f'{os.getloadavg()[0]:.2f}')
    return out


def main(argv=None):
    """Print median / p99 step time of both variants and both kernels, and their ratio."""
    parser = argparse.ArgumentParser(
        prog='core_step', description='Time one control + learning step of the core.')
    parser.add_argument('--steps', type=int, default=5000, help='timed steps per variant')
    parser.add_argument('--seed', type=int, default=0, help='seed of weights and plant')
    args, _ = parse(parser, argv)
    for variant in ('region', 'tracking'):
        res = run_kernels(steps=args.steps, seed=args.seed, variant=variant,
                          log=lambda text: None)
        for kernel, r in res.items():
            print(f'core step [{r["variant"]:8s} {r["network"]}, {kernel}]: median '
                  f'{r["median_us"]:.1f} us, p99 {r["p99_us"]:.1f} us, mean {r["mean_us"]:.1f} '
                  f'us over {r["steps"]} steps (final |dx| {r["final_error_mm"]:.2f} mm; '
                  f'one 3x3 SVD {r["ref_svd_us"]:.1f} us)')
        if 'numba' in res:
            print(f'  numba / numpy (median): '
                  f'{res["numba"]["median_us"] / res["numpy"]["median_us"]:.3f}')
    print(f'load average (1, 5, 15 min): {", ".join(f"{v:.2f}" for v in os.getloadavg())}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
