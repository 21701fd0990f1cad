"""
Collect data near home and pre-train the network (executable ``pretrain``).

::

    pretrain --output WEIGHTS.npz [--samples N] [--box RAD] [--seed S] [--epochs E]
             [--dataset-out D.npz] [--config YAML]

Section 4 of Matsuno and Cheah: the deep Jacobian network is pre-trained
offline on data collected only around home.  The data come from the MuJoCo
arm core (no ROS needed, :mod:`dlc_ros.tools.collect`; ``--robot``, default
the UR5e): smooth random motion of the controlled joints (UR5e: the three
major ones, Panda: all seven) within +-``box`` rad of home, tool0 measured at
500 Hz, velocities by finite differences of the measurements.  The fit is
:func:`dlc_ros.core.pretrain.pretrain` (Adam on ||xdot - J_hat(q) qdot||^2,
then a ridge fit of the module heads Wo_l of eq1).  The output is a weights
file (:mod:`dlc_ros.core.weights_io`) for the controller's ``weights_file``
parameter; its network shape (hidden sizes, activation, init seed and scale)
is the one of ``--config`` (a controller params YAML, default the paper's).

The head ridge is 1e-3 (relative to the sample count): a tiny ridge gives
heads with norms in the thousands, and the observers of eq1 then diverge.
"""

import argparse
import os
import sys
import time

import numpy as np

from dlc_ros import robots
from dlc_ros.cli import parse
from dlc_ros.core.config import ConfigError, ControllerConfig, PARAMETER_SPECS
from dlc_ros.core.controller import DeepJacobianController
from dlc_ros.core.dataset import save_dataset
from dlc_ros.core.pretrain import pretrain
from dlc_ros.tools import collect

HEAD_RIDGE = 1e-3
LEARNING_RATE = 3e-3
BATCH_SIZE = 256
NODE_NAME = 'dlc_controller'


def load_config(path):
    """Return the ControllerConfig of the ``dlc_controller`` section of a params YAML."""
    from dlc_ros.resources import read_params
    values = read_params(path, NODE_NAME)
    core = {s.name for s in PARAMETER_SPECS}
    return ControllerConfig.from_dict({k: v for k, v in values.items() if k in core})


def build_weights(output, samples=3000, box=0.3, seed=0, epochs=300, dataset_out=None,
                  config=None, log=print, robot=robots.DEFAULT_ROBOT):
    """
    Collect, pre-train and write ``output``; return the summary dict.

    config: ControllerConfig giving the network shape (default: the paper's).
    Summary: dataset info, initial/final loss (m^2/s^2), per-module head loss,
    weight norms per layer, relative errors of J_hat vs the simulator's exact
    Jacobian at home, in the box (held-out) and on the lemniscate.
    """
    config = config or ControllerConfig()
    arm = robots.get(robot)
    home = arm.home[arm.controlled_indices()]
    t0 = time.monotonic()
    log(f'pretrain: collecting {samples} samples within +-{box} rad of home from the '
        f'MuJoCo {arm.name} ({len(home)} joints, 500 Hz, finite differences of the '
        'measured pose) ...')
    ds, info = collect.collect(samples, box, seed, robot=arm)
    log(f'pretrain: {info["duration"]:.0f} s of motion, q in [{_fmt(info["q_min"])}] .. '
        f'[{_fmt(info["q_max"])}] rad, qdot RMS [{_fmt(info["qdot_rms"])}] rad/s '
        f'({time.monotonic() - t0:.1f} s)')
    if dataset_out:
        save_dataset(dataset_out, ds, info)
        log(f'pretrain: dataset written to {dataset_out}')
    ctrl = DeepJacobianController(config, len(home))
    every = max(1, epochs // 10)

    def progress(epoch, value):
        if (epoch + 1) % every == 0 or epoch + 1 == epochs:
            log(f'pretrain: epoch {epoch + 1:4d}/{epochs}  loss {value:.3e} (m/s)^2  '
                f'({time.monotonic() - t0:.1f} s)')

    res = pretrain(ctrl.network, ds, epochs=epochs, learning_rate=LEARNING_RATE,
                   batch_size=BATCH_SIZE, seed=seed, callback=progress, head_ridge=HEAD_RIDGE)
    rng = np.random.default_rng(seed + 1)
    held_out = home + rng.uniform(-box, box, (200, len(home)))
    summary = {
        'dataset': info, 'epochs': epochs, 'learning_rate': LEARNING_RATE,
        'batch_size': BATCH_SIZE, 'head_ridge': HEAD_RIDGE,
        'initial_loss': res.initial_loss, 'final_loss': res.final_loss,
        'head_losses': list(res.head_losses),
        'weight_norms': dict(zip(ctrl.network.layer_names(),
                                 ctrl.network.weight_norms().tolist())),
        'robot': arm.name,
        'jacobian_error_home': float(collect.jacobian_errors(ctrl.jacobian, home, arm)[0]),
        'jacobian_error_box': float(np.mean(collect.jacobian_errors(ctrl.jacobian, held_out,
                                                                    arm))),
        'jacobian_error_lemniscate': float(np.mean(collect.jacobian_errors(
            ctrl.jacobian, collect.lemniscate_configurations(robot=arm), arm))),
        'hidden_sizes': list(config.hidden_sizes), 'activation': config.activation,
    }
    folder = os.path.dirname(os.path.abspath(output))
    os.makedirs(folder, exist_ok=True)
    ctrl.save(output, {'pretrain': {k: v for k, v in summary.items() if k != 'dataset'},
                       'dataset': info})
    summary['seconds'] = time.monotonic() - t0
    return summary


def summary_lines(s):
    """Human-readable lines of a :func:`build_weights` summary."""
    norms = ', '.join(f'{k} {v:.3g}' for k, v in s['weight_norms'].items())
    heads = ', '.join(f'l{i + 1} {v:.3e}' for i, v in enumerate(s['head_losses']))
    return [
        f'loss {s["initial_loss"]:.3e} -> {s["final_loss"]:.3e} (m/s)^2; module heads '
        f'(ridge {s["head_ridge"]:g}): {heads}',
        f'weight norms: {norms}',
        'relative error ||J_hat - J||/||J|| vs the simulator: home '
        f'{s["jacobian_error_home"]:.3f}, held-out in the box {s["jacobian_error_box"]:.3f}, '
        f'on the lemniscate (outside the data, for information) '
        f'{s["jacobian_error_lemniscate"]:.3f}',
    ]


def _fmt(values):
    return ', '.join(f'{v:.3f}' for v in values)


def build_parser():
    """Return the command-line parser of ``pretrain``."""
    p = argparse.ArgumentParser(
        prog='pretrain',
        description='Collect (q, qdot, xdot) near home from the MuJoCo arm and pre-train the '
                    'deep Jacobian network; writes a weights file for the controller '
                    'parameter weights_file.')
    p.add_argument('--robot', choices=robots.ROBOTS, default=robots.DEFAULT_ROBOT,
                   help='robot description (default ur5e)')
    p.add_argument('--output', '-o', required=True, help='weights file to write (.npz)')
    p.add_argument('--samples', type=int, default=3000, help='dataset size (default 3000)')
    p.add_argument('--box', type=float, default=0.3,
                   help='half-width of the joint box around home, rad (default 0.3)')
    p.add_argument('--seed', type=int, default=0, help='seed of motion, subset and batches')
    p.add_argument('--epochs', type=int, default=300, help='training epochs (default 300)')
    p.add_argument('--dataset-out', metavar='D.npz', help='also write the dataset file')
    p.add_argument('--config', metavar='YAML',
                   help='controller params file giving the network shape (default: paper)')
    return p


def main(argv=None):
    """Entry point of ``ros2 run dlc_ros pretrain``."""
    args, _ = parse(build_parser(), argv)
    if args.samples < 10 or args.epochs < 1 or not 0.0 < args.box <= 1.5:
        print('pretrain: need --samples >= 10, --epochs >= 1 and 0 < --box <= 1.5 rad',
              file=sys.stderr)
        return 2
    try:
        config = load_config(args.config) if args.config else None
        s = build_weights(args.output, args.samples, args.box, args.seed, args.epochs,
                          args.dataset_out, config, log=lambda t: print(t, flush=True),
                          robot=args.robot)
    except (OSError, ConfigError, ValueError) as exc:
        print(f'pretrain: error: {exc}', file=sys.stderr)
        return 1
    for line in summary_lines(s):
        print(f'pretrain: {line}')
    print(f'pretrain: wrote {args.output} in {s["seconds"]:.1f} s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
