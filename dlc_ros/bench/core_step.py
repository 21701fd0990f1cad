"""
Micro-benchmark: one control + learning step of the paper's network.

Times DeepJacobianController.step (m = 3, 3-24-24-24-3 sigmoid, n = 4, two
estimated-error modules, learning on) inside a closed loop on a kinematic
plant whose Jacobian is another network of the same shape, so the observer
solve and the update laws see realistic, changing errors.  Only the step is
timed (time.perf_counter_ns around each call).  Issue 16's targets for
``benchmark core`` (bench.compute, the UR5e plant): deep_tracking median <= 40 us,
p99 <= 100 us, the oracle A0 <= 15 us.
"""

import argparse
import sys
import time

import numpy as np

from dlc_ros.cli import parse
from dlc_ros.core.config import ControllerConfig
from dlc_ros.core.controller import DeepJacobianController
from dlc_ros.core.network import ColumnNetworks


def run(steps=5000, seed=0, variant='region', warmup=200, dt=0.002):
    """
    Return timing of ``steps`` controller steps (after ``warmup`` untimed ones).

    Keys: median_us, p99_us, mean_us, max_us, steps, variant, network,
    final_error_mm (|x - x_d| at the end, a sanity check that the loop ran),
    ref_svd_us (median time of one 3x3 numpy SVD, to judge machine load).
    """
    cfg = ControllerConfig(variant=variant, init_seed=seed, kp_ramp_duration=2.0)
    if variant == 'tracking':
        cfg = ControllerConfig.tracking(init_seed=seed)
    ctrl = DeepJacobianController(cfg)
    plant = ColumnNetworks(3, 3, cfg.hidden_sizes, seed=seed + 1)
    rng = np.random.default_rng(seed)
    ctrl.network.set_weights({k: w * (1.0 + 0.2 * rng.standard_normal(w.shape))
                              for k, w in plant.get_weights().items()})
    q, qdot, x = np.array([0.3, -0.8, 1.0]), np.zeros(3), np.zeros(3)
    ctrl.reset(x)
    times = np.empty(steps)
    for i in range(warmup + steps):
        t = i * dt
        w = 2.0 * np.pi / 8.0
        x_d = 0.03 * np.array([np.sin(w * t), np.sin(2 * w * t), 0.5 * np.sin(w * t)])
        xdot_d = 0.03 * w * np.array([np.cos(w * t), 2 * np.cos(2 * w * t),
                                      0.5 * np.cos(w * t)])
        t0 = time.perf_counter_ns()
        res = ctrl.step(q, qdot, x, x_d, xdot_d, dt, t)
        elapsed = time.perf_counter_ns() - t0
        if i >= warmup:
            times[i - warmup] = elapsed * 1e-3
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
                mean_us=float(np.mean(times)), max_us=float(np.max(times)), steps=int(steps),
                variant=variant, network='3-' + '-'.join(map(str, cfg.hidden_sizes)) + '-3',
                final_error_mm=float(np.linalg.norm(x - x_d) * 1e3),
                ref_svd_us=float(np.median(ref)))


def main(argv=None):
    """Print median / p99 step time of both variants."""
    parser = argparse.ArgumentParser(
        prog='core_step', description='Time one control + learning step of the core.')
    parser.add_argument('--steps', type=int, default=5000, help='timed steps per variant')
    parser.add_argument('--seed', type=int, default=0, help='seed of weights and plant')
    args, _ = parse(parser, argv)
    for variant in ('region', 'tracking'):
        r = run(steps=args.steps, seed=args.seed, variant=variant)
        print(f'core step [{r["variant"]:8s} {r["network"]}]: median {r["median_us"]:.1f} us, '
              f'p99 {r["p99_us"]:.1f} us, mean {r["mean_us"]:.1f} us over {r["steps"]} steps '
              f'(final |dx| {r["final_error_mm"]:.2f} mm; one 3x3 SVD {r["ref_svd_us"]:.1f} us)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
