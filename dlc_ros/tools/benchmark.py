"""
Benchmark every controller (executable ``benchmark``); figures only, no pass/fail.

Suites (default: all that are available):

- ``core``: compute time per controller step (median, p99) of every
  controller (dlc_ros.bench.compute), plus the core's own micro-benchmark;
- ``tracking``: every controller closed loop on the in-process MuJoCo UR5e
  at 500 Hz on the paper's lemniscate and a circle (dlc_ros.bench.tracking);
- ``sim``: the simulator's benchmark (sim_bridge.bench.run);
- ``pipeline``: real-time factor of the ROS pipeline in lockstep with and
  without recording and the joint-state-to-command latency in realtime mode
  (dlc_ros.bench.pipeline).

``--condition NAME ...`` (ideal, camera, tool, camera+tool or all) runs the
tracking suite under those sensing conditions (dlc_ros.bench.conditions)
for ``--seeds`` seeds in a pool of ``--workers`` processes and prints one
table per trajectory (conditions as columns); ``--figure FILE`` draws the
comparison (dlc_ros.bench.condition_grid).

``--quick`` shortens laps (T = 8 s lemniscate, 5 s circle), timing samples
and pipeline windows.  ``--json FILE`` writes every figure.
"""

import argparse
import json
import platform
import sys
import time

from dlc_ros.bench.conditions import NAMES as CONDITION_NAMES
from dlc_ros.cli import parse

SUITES = ('core', 'tracking', 'sim', 'pipeline')


def _parser():
    p = argparse.ArgumentParser(prog='benchmark', description=__doc__.split('\n')[1].strip())
    p.add_argument('suites', nargs='*', metavar='SUITE',
                   help=f'suites to run, of {", ".join(SUITES)} (default: all available)')
    p.add_argument('--json', metavar='FILE', help='write all figures to FILE (JSON)')
    p.add_argument('--quick', action='store_true', help='shorter laps and windows')
    p.add_argument('--laps', type=int, default=3, help='laps per trajectory (default 3)')
    p.add_argument('--controllers', nargs='+', metavar='NAME',
                   help='controllers of the core/tracking suites (default: all)')
    p.add_argument('--trajectories', nargs='+', default=['lemniscate', 'circle'],
                   choices=['lemniscate', 'circle'], help='tracking suite trajectories')
    p.add_argument('--set', nargs='+', default=[], metavar='NAME=VALUE',
                   help='ControllerConfig settings for the deep-network controllers of the '
                        'tracking suite (deep_*, A1, A5), e.g. --set beta_tracking_input=0')
    p.add_argument('--condition', nargs='+', metavar='NAME',
                   help='tracking suite under sensing conditions: '
                        f'{", ".join(CONDITION_NAMES)} or all')
    p.add_argument('--seeds', type=int, default=3,
                   help='seeds per run with --condition (sensor noise and priors; default 3)')
    p.add_argument('--workers', type=int, default=2,
                   help='worker processes with --condition (default 2)')
    p.add_argument('--figure', metavar='FILE', help='with --condition: comparison figure (PNG)')
    return p


def _overrides(items):
    """Return {name: value} from NAME=VALUE strings (numbers, true/false or text)."""
    out = {}
    for item in items:
        name, sep, text = item.partition('=')
        if not sep:
            raise ValueError(f'--set {item!r}: expected NAME=VALUE')
        low = text.lower()
        if low in ('true', 'false'):
            out[name] = low == 'true'
            continue
        try:
            out[name] = int(text)
        except ValueError:
            try:
                out[name] = float(text)
            except ValueError:
                out[name] = text
    return out


def _log(text):
    print(text, flush=True)


def _suite_core(args, out):
    from dlc_ros.bench import compute
    from dlc_ros.bench.roster import NAMES
    from dlc_ros.bench.table import core_table
    res = compute.run(args.controllers or NAMES, steps=1000 if args.quick else 3000, log=_log)
    out['core'] = res
    return core_table(res)


def gains_text(overrides):
    """Return the lines naming the gains the tracking suite runs with (and their source)."""
    from dlc_ros.bench.roster import configs
    from dlc_ros.tools.experiment_config import gains_line, params_files
    region, tracking = configs(overrides)
    changed = ' '.join(f'{k}={v}' for k, v in overrides.items())
    lines = []
    for variant, config in (('tracking', tracking), ('region', region)):
        source = ' + '.join(params_files(variant)) + (f' + --set {changed}' if changed else '')
        lines.append(f'gains {variant} ({source}):\n  {gains_line(config)}')
    lines.append('deep_region runs with the region gains, every other controller with the '
                 'tracking gains')
    return '\n'.join(lines)


def _suite_tracking(args, out):
    from dlc_ros.bench import tracking
    from dlc_ros.bench.roster import configs, NAMES
    from dlc_ros.bench.table import tracking_table
    from dlc_ros.tools.experiment_config import gains
    overrides = _overrides(args.set)
    gains_lines = gains_text(overrides)
    _log(gains_lines)
    region, tracking_cfg = configs(overrides)
    out['gains'] = {'region': gains(region), 'tracking': gains(tracking_cfg)}
    if args.condition:
        return _condition_grid(args, out, overrides)
    rows = tracking.run(args.controllers or NAMES, args.trajectories, laps=args.laps,
                        quick=args.quick, log=_log, deep_overrides=overrides)
    out['deep_overrides'] = overrides
    out['tracking'] = rows
    return gains_lines + '\n\n' + tracking_table(rows)


def _condition_grid(args, out, overrides):
    from dlc_ros.bench import condition_grid as grid
    from dlc_ros.bench.conditions import describe, get
    from dlc_ros.bench.roster import NAMES
    names = list(CONDITION_NAMES) if 'all' in args.condition else list(args.condition)
    controllers = args.controllers or list(NAMES)
    rows = grid.run(controllers, args.trajectories, names, range(args.seeds), laps=args.laps,
                    quick=args.quick, deep_overrides=overrides, workers=args.workers,
                    log=_log)
    agg = grid.aggregate(rows)
    out['deep_overrides'] = overrides
    out['conditions'] = {n: describe(get(n)) for n in names}
    out['tracking'] = rows
    out['condition_summary'] = [dict(trajectory=k[0], condition=k[1], controller=k[2], **v)
                                for k, v in agg.items()]
    text = grid.tables(agg, controllers, args.trajectories, names)
    if args.figure:
        grid.figure(agg, controllers, args.trajectories, names, args.figure)
        text += f'\n\nfigure written to {args.figure}'
    lines = [describe(get(n)) for n in names]
    return ('\n'.join(lines) + '\nsame gains in every condition:\n' + gains_text(overrides)
            + '\n\n' + text)


def _suite_sim(args, out):
    try:
        from sim_bridge import bench
    except ImportError as exc:
        return f'skipped: sim_bridge.bench not importable ({exc})'
    res = bench.run(core_seconds=3.0 if args.quick else 10.0,
                    node_seconds=3.0 if args.quick else 5.0)
    out['sim'] = res
    return '\n'.join(f'{k}: {v:.3f}' if isinstance(v, float) else f'{k}: {v}'
                     for k, v in res.items())


def _suite_pipeline(args, out):
    from dlc_ros.bench import pipeline
    reason = pipeline.available()
    if reason:
        out['pipeline'] = {'skipped': reason}
        return f'skipped: the ROS pipeline is not importable ({reason})'
    res = pipeline.run(seconds=4.0 if args.quick else 10.0, warmup=2.0 if args.quick else 3.0,
                       log=_log)
    out['pipeline'] = res
    lat = res.get('latency') or {}
    return '\n'.join([
        f'lockstep real-time factor, no recording:   {_f(res.get("lockstep_rtf"))}',
        f'lockstep real-time factor, with recording: {_f(res.get("lockstep_rtf_recording"))}',
        f'realtime mode publish rate:                {_f(res.get("realtime_rate_hz"))} Hz',
        f'joint state -> command latency:            median {_f(lat.get("median_us"), ".0f")}'
        f' us, p99 {_f(lat.get("p99_us"), ".0f")} us (n = {lat.get("n", 0)})',
        f'states without a command:                  '
        f'{100.0 * res.get("states_without_command", 0.0):.1f} %'])


def _f(v, fmt='.2f'):
    return 'n/a' if v is None else format(v, fmt)


def main(argv=None):
    """Entry point of ``ros2 run dlc_ros benchmark``."""
    args, _ = parse(_parser(), argv)
    unknown = [s for s in args.suites if s not in SUITES]
    if unknown:
        print(f'benchmark: unknown suite(s) {unknown}; choose from {list(SUITES)}',
              file=sys.stderr)
        return 2
    bad = [c for c in args.condition or () if c != 'all' and c not in CONDITION_NAMES]
    if bad or args.seeds < 1 or args.workers < 1:
        print(f'benchmark: need --seeds >= 1, --workers >= 1 and conditions of '
              f'{list(CONDITION_NAMES)} or all (got {bad or ""})', file=sys.stderr)
        return 2
    suites = args.suites or list(SUITES)
    out = {'machine': {'python': platform.python_version(), 'platform': platform.platform(),
                       'processor': platform.processor()},
           'command': 'benchmark ' + ' '.join(sys.argv[1:] if argv is None else argv)}
    texts = []
    runners = {'core': _suite_core, 'tracking': _suite_tracking, 'sim': _suite_sim,
               'pipeline': _suite_pipeline}
    for suite in suites:
        _log(f'== {suite}')
        t0 = time.perf_counter()
        try:
            text = runners[suite](args, out)
        except Exception as exc:  # noqa: B902 - one failing suite must not hide the others
            text = f'failed: {type(exc).__name__}: {exc}'
            out.setdefault('failed', {})[suite] = text
        out.setdefault('wall_s', {})[suite] = time.perf_counter() - t0
        texts.append((suite, text))
    print()
    for suite, text in texts:
        print(f'## {suite}\n\n{text}\n')
    if args.json:
        with open(args.json, 'w') as f:
            json.dump(out, f, indent=1, default=float)
        print(f'figures written to {args.json}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
