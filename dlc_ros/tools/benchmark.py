"""
Benchmark every controller (executable ``benchmark``); figures only, no pass/fail.

Suites (default: all that are available):

- ``core``: compute time per controller step (median, p99) of every
  controller (dlc_ros.bench.compute), plus the core's own micro-benchmark;
  both core kernels (core_kernel numpy and numba) side by side in the same
  run, their ratio and the load average;
- ``tracking``: every controller closed loop on the in-process MuJoCo UR5e
  at 500 Hz on the paper's lemniscate and a circle (dlc_ros.bench.tracking);
- ``sim``: the simulator's benchmark (sim_bridge.bench.run);
- ``pipeline``: the rclpy ping-pong floor, real-time factor of the ROS
  pipeline in lockstep with and without recording, the joint-state-to-command
  latency and the states without a command in realtime mode, each with the
  load average (dlc_ros.bench.pipeline; options ``--executor``,
  ``--diagnostics-decimation``, ``--joint-state-first``, ``--hog``,
  ``--recorder-scheduling``, ``--loop-scheduling``, ``--no-tap-session``,
  ``--probe-states``, ``--profile``,
  docs/realtime.md);
- ``sweep`` (only when named): learning gain x leakage x prior seed x
  trajectory x controller grid in a pool of ``--workers`` processes, JSON,
  tables, heat map and learning curves in ``--out`` and the gain rule's
  choice (dlc_ros.bench.sweep, docs/gains.md).

The tracking suite also prints the RMS and max of every lap (learning
curves); with ``--json FILE`` it draws them to FILE's name + ``_laps.png``.

``--condition NAME ...`` (ideal, camera, tool, camera+tool or all) runs the
tracking suite under those sensing conditions (dlc_ros.bench.conditions)
for ``--seeds`` seeds in a pool of ``--workers`` processes and prints one
table per trajectory (conditions as columns); ``--figure FILE`` draws the
comparison (dlc_ros.bench.condition_grid).

``--robot NAME`` (dlc_ros.robots, default ur5e) runs the core and tracking
suites on that arm: its controlled joints (Panda: all seven), pre-training
near its home, the lemniscate moved into its workspace (the circle and the
Lissajous figure are UR5e-only).

``--quick`` shortens laps (T = 8 s lemniscate, 5 s circle), timing samples
and pipeline windows.  ``--json FILE`` writes every figure.
"""

import argparse
import json
import os
import platform
import sys
import time

from dlc_ros import robots
from dlc_ros.bench.conditions import NAMES as CONDITION_NAMES
from dlc_ros.cli import parse
from dlc_ros.ros.executors import DEFAULT_EXECUTOR, EXECUTORS

TRAJECTORY_KINDS = ('lemniscate', 'circle', 'lissajous', 'lemniscate_direct',
                    'lemniscate_from_initial')

SUITES = ('core', 'tracking', 'sim', 'pipeline', 'sweep')
DEFAULT_SUITES = ('core', 'tracking', 'sim', 'pipeline')


def _parser():
    p = argparse.ArgumentParser(prog='benchmark', description=__doc__.split('\n')[1].strip())
    p.add_argument('suites', nargs='*', metavar='SUITE',
                   help=f'suites to run, of {", ".join(SUITES)} (default: all but sweep)')
    p.add_argument('--json', metavar='FILE', help='write all figures to FILE (JSON)')
    p.add_argument('--quick', action='store_true', help='shorter laps and windows')
    p.add_argument('--laps', type=int, default=3, help='laps per trajectory (default 3)')
    p.add_argument('--controllers', nargs='+', metavar='NAME',
                   help='controllers of the core/tracking suites (default: all)')
    p.add_argument('--trajectories', nargs='+', default=None, choices=list(TRAJECTORY_KINDS),
                   help='trajectories (default: lemniscate circle; sweep: lemniscate circle '
                        'lissajous)')
    p.add_argument('--set', nargs='+', default=[], metavar='NAME=VALUE',
                   help='ControllerConfig settings for the deep-network controllers of the '
                        'tracking suite (deep_*, A1, A5), e.g. --set beta_tracking_input=0')
    p.add_argument('--condition', nargs='+', metavar='NAME',
                   help='tracking suite (and sweep: one more axis) under sensing conditions: '
                        f'{", ".join(CONDITION_NAMES)} or all')
    p.add_argument('--seeds', type=int, default=3,
                   help='seeds per run with --condition (sensor noise and priors; default 3)')
    p.add_argument('--workers', type=int, default=2,
                   help='worker processes with --condition (default 2)')
    p.add_argument('--figure', metavar='FILE', help='with --condition: comparison figure (PNG)')
    p.add_argument('--checkpoint', metavar='FILE',
                   help='with --condition: append each finished run to FILE (JSON lines) '
                        'and skip the runs already in it (resume)')
    p.add_argument('--robot', choices=robots.ROBOTS, default=robots.DEFAULT_ROBOT,
                   help='arm of the core and tracking suites (default ur5e; another arm: '
                        'lemniscate trajectories only, no --condition)')
    p.add_argument('--kp-ramp-start', choices=('plan', 'lemniscate'), default='plan',
                   help='k_p ramp clock: plan (the trajectory start; default) or lemniscate '
                        '(the first lap starts it, the paper\'s t/T; see docs/gains.md 0a)')
    g = p.add_argument_group('sweep')
    g.add_argument('--alphas', nargs='+', type=float, default=None,
                   help='learning gains (every alpha_*) of the sweep (default 64 256 1024)')
    g.add_argument('--betas', nargs='+', type=float, default=None,
                   help='leakages (every beta_*) of the sweep (default 0.001 0.01)')
    g.add_argument('--sweep-seeds', nargs='+', type=int, default=[0, 1, 2],
                   help='pre-training seeds of the sweep (default 0 1 2)')
    g.add_argument('--priors', nargs='+', default=['default'],
                   help='pre-trainings of the sweep: default, poor (dlc_ros.bench.sweep.PRIORS)')
    g.add_argument('--out', metavar='DIR', default='sweep_out',
                   help='sweep output directory (default ./sweep_out)')
    g.add_argument('--include', nargs='+', default=[], metavar='JSONL',
                   help='rows of earlier sweeps (their sweep_rows.jsonl) analysed with this '
                        'one (the grid is extended, not rerun)')
    g = p.add_argument_group('pipeline suite (docs/realtime.md)')
    g.add_argument('--executor', choices=EXECUTORS, default=DEFAULT_EXECUTOR,
                   help='rclpy executor of every pipeline process (default '
                        f'{DEFAULT_EXECUTOR}, the executables\' default)')
    g.add_argument('--diagnostics-decimation', type=int, default=1, metavar='N',
                   help="controller's diagnostics_decimation (default 1: every step)")
    g.add_argument('--joint-state-first', action='store_true',
                   help='simulator publishes the joint state before the pose (the old order)')
    g.add_argument('--recorder-scheduling', default='other', metavar='CLASS',
                   help="the recorder's --scheduling: other (default, as the executable), "
                        'batch, idle or fifo:N')
    g.add_argument('--loop-scheduling', default='', metavar='CLASS',
                   help='scheduling class of the controller and simulator processes, e.g. '
                        'fifo:50 (SCHED_FIFO, needs root or an rtprio limit); default: '
                        "this process's")
    g.add_argument('--no-tap-session', action='store_true',
                   help='skip the lockstep session recording with in-process taps '
                        '(record_tap: controller and simulator spool their per-step topics, '
                        'the recorder merges them)')
    g.add_argument('--probe-states', action='store_true',
                   help='lockstep: the probe reads every joint state and command too (one more '
                        'DDS reader of each, as before; default: the simulator\'s /diagnostics)')
    g.add_argument('--hog', action='store_true',
                   help='run the pipeline suite next to one busy process per core')
    g.add_argument('--profile', metavar='DIR', default='',
                   help='cProfile the controller and simulator processes into DIR and print '
                        'their top functions')
    g.add_argument('--seconds', type=float, default=None,
                   help='pipeline measurement window per session (default 10, quick 4)')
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
    res = compute.run(args.controllers or NAMES, steps=1000 if args.quick else 3000, log=_log,
                      robot=args.robot)
    out['core'] = res
    return core_table(res)


def gains_text(overrides):
    """Return the lines naming the gains the tracking suite runs with (and their source)."""
    from dlc_ros.bench.roster import configs
    from dlc_ros.experiment_config import gains_line, params_files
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
    from dlc_ros.experiment_config import gains
    overrides = _overrides(args.set)
    gains_lines = gains_text(overrides)
    _log(gains_lines)
    region, tracking_cfg = configs(overrides)
    out['gains'] = {'region': gains(region), 'tracking': gains(tracking_cfg)}
    if args.condition:
        if args.robot != robots.DEFAULT_ROBOT:
            raise ValueError('--condition runs on the UR5e only (no --robot)')
        return _condition_grid(args, out, overrides)
    rows = tracking.run(args.controllers or NAMES, _kinds(args), laps=args.laps,
                        quick=args.quick, log=_log, deep_overrides=overrides,
                        kp_ramp_start=args.kp_ramp_start, robot=args.robot)
    out['deep_overrides'] = overrides
    out['tracking'] = rows
    text = gains_lines + '\n\n' + tracking_table(rows) + '\n\n' + lap_table(rows)
    if args.json:
        path = os.path.splitext(args.json)[0] + '_laps.png'
        lap_figure(rows, path)
        text += f'\n\nper-lap figure written to {path}'
    return text


def _suite_sweep(args, out):
    from dlc_ros.bench import sweep
    controllers = args.controllers or list(sweep.CONTROLLERS)
    job_list = sweep.jobs(controllers, args.trajectories or list(sweep.TRAJECTORIES),
                          args.alphas or list(sweep.ALPHAS), args.betas or list(sweep.BETAS),
                          args.sweep_seeds, args.priors, laps=args.laps,
                          lap_period=8.0 if args.quick else None,
                          extra=_overrides(args.set),
                          sensing=_sweep_conditions(args))
    os.makedirs(args.out, exist_ok=True)
    rows = sweep.run(job_list, workers=args.workers, log=_log,
                     partial=os.path.join(args.out, 'sweep_rows.jsonl'))
    rows += sweep.read_rows(args.include)
    paths, text = sweep.write(rows, args.out, out['command'])
    out['sweep'] = {'out': paths, 'runs': len(rows)}
    return text + '\n\n' + '\n'.join(f'{k} written to {v}' for k, v in paths.items())


def _sweep_conditions(args):
    """Return the sweep's sensing conditions: --condition (all: every one), default ideal."""
    if not args.condition:
        return ('ideal',)
    return tuple(CONDITION_NAMES) if 'all' in args.condition else tuple(args.condition)


def _kinds(args):
    """Return the tracking suite's trajectories (default: lemniscate and circle, or lemniscate)."""
    if args.robot != robots.DEFAULT_ROBOT:
        return args.trajectories or ['lemniscate']
    return args.trajectories or ['lemniscate', 'circle']


def lap_table(rows):
    """Return the learning-curve table: RMS and max |dx| of every lap, mm."""
    from dlc_ros.bench.table import render
    laps = max((len(r.get('lap_rms_mm') or ()) for r in rows), default=0)
    data = []
    for r in rows:
        rms, mx = r.get('lap_rms_mm') or [], r.get('lap_max_mm') or []
        data.append([f'{r["trajectory"]} / {r["controller"]}']
                    + [f'{_f(a, ".3f")} / {_f(b, ".3f")}' for a, b in zip(rms, mx)]
                    + ['n/a'] * (laps - len(rms)))
    headers = ['trajectory / controller'] + [f'lap {k + 1} RMS / max mm' for k in range(laps)]
    return render(headers, data, ('s',) * (laps + 1))


def lap_figure(rows, path):
    """Draw RMS |dx| per lap of every run (one panel per trajectory) to path (PNG)."""
    from dlc_ros.report.figures import plot_lap_curves
    panels = {}
    for r in rows:
        panels.setdefault(r['trajectory'], []).append((r['controller'],
                                                       r.get('lap_rms_mm') or []))
    return plot_lap_curves(panels, path)


def _condition_grid(args, out, overrides):
    from dlc_ros.bench import condition_grid as grid
    from dlc_ros.bench.conditions import describe, get
    from dlc_ros.bench.roster import NAMES
    names = list(CONDITION_NAMES) if 'all' in args.condition else list(args.condition)
    controllers = args.controllers or list(NAMES)
    rows = grid.run(controllers, _kinds(args), names, range(args.seeds), laps=args.laps,
                    quick=args.quick, deep_overrides=overrides, workers=args.workers,
                    log=_log, checkpoint=args.checkpoint, kp_ramp_start=args.kp_ramp_start)
    agg = grid.aggregate(rows)
    out['deep_overrides'] = overrides
    out['conditions'] = {n: describe(get(n)) for n in names}
    out['tracking'] = rows
    out['condition_summary'] = [dict(trajectory=k[0], condition=k[1], controller=k[2], **v)
                                for k, v in agg.items()]
    text = (grid.compact_table(agg, controllers, _kinds(args), names) + '\n\n'
            + grid.tables(agg, controllers, _kinds(args), names))
    if args.figure:
        grid.figure(agg, controllers, _kinds(args), names, args.figure)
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
    settings = pipeline.Settings(executor=args.executor,
                                 diagnostics_decimation=args.diagnostics_decimation,
                                 joint_state_last=not args.joint_state_first, hog=args.hog,
                                 profile_dir=args.profile,
                                 recorder_scheduling=args.recorder_scheduling,
                                 loop_scheduling=args.loop_scheduling,
                                 tap_session=not args.no_tap_session,
                                 probe_states=args.probe_states)
    seconds = args.seconds or (4.0 if args.quick else 10.0)
    res = pipeline.run(seconds=seconds, warmup=2.0 if args.quick else 3.0, log=_log,
                       settings=settings)
    out['pipeline'] = res
    lat = res.get('latency') or {}
    pp = res.get('pingpong') or {}
    unanswered = res.get('states_without_command')

    def load(key):
        return ', '.join(f'{v:.2f}' for v in res.get(key) or ())
    floor = pp.get('median_us')

    def rtf(key):
        """Return the real-time factor and the wall time of a step in floor round trips."""
        v = res.get(key)
        if not v or not floor:
            return _f(v)
        return f'{v:.2f} (a step every {2000.0 / v:.0f} us = {2000.0 / v / floor:.2f} floor RTTs)'

    def ratio(v):
        return f' = {v / floor:.2f} floor RTTs' if v and floor else ''
    lines = [
        f'settings: {settings}',
        f'rclpy ping-pong floor (round trip):         median {_f(pp.get("median_us"), ".0f")}'
        f' us, p99 {_f(pp.get("p99_us"), ".0f")} us (load {load_of(pp)})',
        '  CPU per round trip (each side takes one message and writes one): '
        + (', '.join(f'{k} {v:.0f} us' for k, v in (pp.get('cpu_us_per_rtt') or {}).items())
           or 'n/a'),
        f'lockstep real-time factor, no recording:   {rtf("lockstep_rtf")}'
        f' (load {load("lockstep_rtf_loadavg")})',
        'lockstep real-time factor, with recording: ' + (
            'skipped: ' + res['lockstep_rtf_recording_skipped']
            if res.get('lockstep_rtf_recording_skipped') else
            f'{rtf("lockstep_rtf_recording")}'
            f' (load {load("lockstep_rtf_recording_loadavg")}; recorded '
            f'{pipeline.recorded_text(res.get("lockstep_rtf_recording_recorded"))})'),
        f'  the same, recording with in-process taps: {rtf("lockstep_rtf_recording_tap")}'
        f' (load {load("lockstep_rtf_recording_tap_loadavg")}; recorded '
        f'{pipeline.recorded_text(res.get("lockstep_rtf_recording_tap_recorded"))})',
        f'realtime mode publish rate:                {_f(res.get("realtime_rate_hz"))} Hz',
        f'joint state -> command latency:            median {_f(lat.get("median_us"), ".0f")}'
        f' us{ratio(lat.get("median_us"))}, p99 {_f(lat.get("p99_us"), ".0f")} us'
        f'{ratio(lat.get("p99_us"))} (n = {lat.get("n", 0)}; load {load("realtime_loadavg")})',
        f'states without a command:                  '
        f'{_f(None if unanswered is None else 100.0 * unanswered, ".1f")} %']
    for key, label in (('lockstep_rtf', 'lockstep'), ('lockstep_rtf_recording',
                                                      'lockstep + recording'),
                       ('lockstep_rtf_recording_tap', 'lockstep + taps'),
                       ('realtime', 'realtime')):
        cpu = res.get(key + '_cpu_us_per_step') or {}
        lines.append(f'CPU per simulator step, {label + ":":22s}'
                     + ', '.join(f'{k} {v:.0f} us' for k, v in cpu.items()))
        wakes = res.get(key + '_wakeups_per_step') or {}
        lines.append('  wake-ups (voluntary context switches) per step: '
                     + ', '.join(f'{k} {v:.2f}' for k, v in wakes.items()))
    if args.profile:
        for name in sorted(os.listdir(args.profile)):
            if name.endswith('.prof'):
                lines += ['', f'profile {name} (own time):',
                          pipeline.profile_summary(os.path.join(args.profile, name))]
    return '\n'.join(lines)


def load_of(figures):
    """Return the load average recorded in a figures dict as text."""
    return ', '.join(f'{v:.2f}' for v in figures.get('loadavg') or ())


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
    suites = args.suites or list(DEFAULT_SUITES)
    out = {'machine': {'python': platform.python_version(), 'platform': platform.platform(),
                       'processor': platform.processor()},
           'command': 'benchmark ' + ' '.join(sys.argv[1:] if argv is None else argv)}
    texts = []
    runners = {'core': _suite_core, 'tracking': _suite_tracking, 'sim': _suite_sim,
               'pipeline': _suite_pipeline, 'sweep': _suite_sweep}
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
