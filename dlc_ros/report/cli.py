"""
MCAP to metrics JSON and figures (executable ``report``).

::

    report RUN.mcap --out DIR [--lap-start S] [--lap-period T] [--laps N]
                    [--bound B] [--variant region|tracking] [--no-figures]

Lap timing comes from the ``dlc_ros`` metadata record(s) of the file (keys
``lap_start`` and ``lap_period`` in seconds on the controller clock, i.e.
the header stamps of ``/dlc_controller/tracking_error``; ``laps``;
``variant``; ``bound`` in m); the options override them.  Without timing the
whole run is one lap.  Writes ``DIR/metrics.json`` and ``DIR/*.png``.
"""

import argparse
import json
import os
import sys

from mcap_ros2.decoder import McapROS2DecodeError

from dlc_ros.cli import parse
from dlc_ros.recording.reader import NotMcapError
from dlc_ros.report import metrics
from dlc_ros.report.loader import load_run

DEFAULT_BOUND = 0.001


def build_parser():
    """Return the command-line parser of ``report``."""
    parser = argparse.ArgumentParser(
        prog='report', description='Metrics JSON and figures from a recorded run (MCAP).')
    parser.add_argument('mcap', help='recorded run (MCAP); a truncated file is read up to '
                        'its last complete chunk')
    parser.add_argument('--out', required=True, help='output folder')
    parser.add_argument('--lap-start', type=float, help='start of lap 1 (s, controller clock)')
    parser.add_argument('--lap-period', type=float, help='lap duration T (s)')
    parser.add_argument('--laps', type=int, help='number of laps')
    parser.add_argument('--bound', type=float, help=f'region bound b (m, default '
                        f'metadata or {DEFAULT_BOUND})')
    parser.add_argument('--variant', choices=('region', 'tracking'),
                        help='controller variant (default: metadata)')
    parser.add_argument('--no-figures', action='store_true', help='write metrics.json only')
    parser.add_argument('--quiet', action='store_true', help='no progress output')
    return parser


def _meta_number(meta, key, cast=float):
    value = meta.get(key)
    if value in (None, ''):
        return None
    try:
        return cast(float(value))
    except ValueError:
        raise ValueError(f"metadata '{key}' = {value!r} is not a number") from None


def settings(meta, lap_start=None, lap_period=None, laps=None, bound=None, variant=None):
    """Merge explicit options over the file's metadata; return the lap settings dict."""
    out = {
        'lap_start': lap_start if lap_start is not None else _meta_number(meta, 'lap_start'),
        'lap_period': lap_period if lap_period is not None
        else _meta_number(meta, 'lap_period'),
        'laps': laps if laps is not None else _meta_number(meta, 'laps', int),
        'bound': bound if bound is not None else _meta_number(meta, 'bound'),
        'variant': variant or meta.get('variant') or None,
        'condition': meta.get('condition') or None,
        'condition_description': meta.get('condition_description') or None,
    }
    if out['bound'] is None:
        out['bound'] = DEFAULT_BOUND
    if not out['bound'] > 0.0:
        raise ValueError(f"bound must be > 0 m, got {out['bound']}")
    if out['lap_period'] is not None and not out['lap_period'] > 0.0:
        raise ValueError(f"lap period must be > 0 s, got {out['lap_period']}")
    if out['laps'] is not None and out['laps'] < 1:
        raise ValueError(f"laps must be >= 1, got {out['laps']}")
    return out


class Progress:
    """Print 'reading FILE  NN %' on stderr every 10 %."""

    def __init__(self, path, stream=None):
        self._path = path
        self._stream = stream or sys.stderr
        self._last = -1

    def __call__(self, fraction):
        step = int(fraction * 10)
        if step > self._last:
            self._last = step
            print(f'report: reading {self._path} {step * 10:3d} %', file=self._stream,
                  flush=True)


def build_report(run, cfg):
    """Compute the metrics dict of a RunData with the merged settings ``cfg``."""
    t = run.tracking.t
    windows = metrics.lap_windows(float(t.min()), float(t.max()), cfg['lap_start'],
                                  cfg['lap_period'], cfg['laps'])
    flags = {lb: run.learning[lb] for lb in metrics.flag_labels(run.learning)}
    result = metrics.compute_metrics(
        (run.tracking.t, run.tracking.v),
        {k: (s.t, s.v) for k, s in run.estimated.items()}, flags, windows, cfg['bound'],
        run.commands if len(run.commands[0]) else None)
    return {'file': os.path.abspath(run.path), 'complete': run.complete,
            'truncated_reason': run.error or None, **cfg,
            'modules': sorted(run.estimated), 'saturation_labels': sorted(flags),
            'topics': dict(sorted(run.counts.items())), **result}


def run_report(path, out_dir, lap_start=None, lap_period=None, laps=None, bound=None,
               variant=None, figures=True, progress=None):
    """
    Load ``path``, write ``out_dir``/metrics.json (and figures); return the metrics dict.

    Options left None come from the file's ``dlc_ros`` metadata.  Raises
    NotMcapError / ValueError with a message for unusable input.
    """
    run = load_run(path, progress=progress)
    if not len(run.tracking):
        raise ValueError(f'{path} has no /dlc_controller/tracking_error messages to report on')
    cfg = settings(run.metadata, lap_start, lap_period, laps, bound, variant)
    report = build_report(run, cfg)
    os.makedirs(out_dir, exist_ok=True)
    if figures:
        from dlc_ros.report.figures import write_figures
        t0 = cfg['lap_start'] if cfg['lap_start'] is not None else float(run.tracking.t[0])
        bound = cfg['bound'] if cfg['variant'] != 'tracking' else None
        title = f"Results of {cfg['variant'] or 'the'} control"
        if cfg['condition_description']:
            title += f"\ncondition {cfg['condition_description']}"
        paths = write_figures(run, out_dir, t0, bound, title)
        if report['laps']:
            from dlc_ros.report.figures import plot_laps
            paths.append(plot_laps(report['laps'], os.path.join(out_dir, 'lap_errors.png'),
                                   f'{title}: error per lap'))
        report['figures'] = [os.path.basename(p) for p in paths]
    with open(os.path.join(out_dir, 'metrics.json'), 'w', encoding='utf-8') as stream:
        json.dump(report, stream, indent=2)
    return report


def summary_lines(report):
    """Short human summary: one line per lap."""
    lines = []
    if not report['complete']:
        lines.append(f"warning: truncated file ({report['truncated_reason']}); "
                     'metrics cover the recovered messages')
    for lap in report['laps']:
        tr = lap['tracking']
        if not tr['samples']:
            lines.append(f"lap {lap['lap']}: no samples")
            continue
        lines.append(f"lap {lap['lap']}: RMS|dx| {tr['rms_norm'] * 1e3:.3f} mm, "
                     f"max {tr['max_norm'] * 1e3:.3f} mm, within b {tr['frac_within_b']:.1%}, "
                     f"within 1.1b {tr['frac_within_1_1b']:.1%}, "
                     f"within 2b {tr['frac_within_2b']:.1%} ({tr['samples']} samples)"
                     + _command_text(lap.get('command')))
    return lines


def _command_text(cmd):
    if not cmd or cmd['rms_change'] is None:
        return ''
    return (f"; command change per step RMS {cmd['rms_change']:.4f} rad/s, "
            f"max {cmd['max_change']:.4f} rad/s")


def main(argv=None):
    """Entry point of ``ros2 run dlc_ros report``."""
    args, _ = parse(build_parser(), argv)
    progress = None if args.quiet else Progress(args.mcap)
    try:
        report = run_report(args.mcap, args.out, args.lap_start, args.lap_period, args.laps,
                            args.bound, args.variant, not args.no_figures, progress)
    except (NotMcapError, ValueError, OSError, McapROS2DecodeError) as exc:
        print(f'report: error: {exc}', file=sys.stderr)
        return 1
    for line in summary_lines(report):
        print(line)
    figures = len(report.get('figures', []))
    print(f"report: wrote {os.path.join(args.out, 'metrics.json')} and {figures} figures")
    return 0


if __name__ == '__main__':
    sys.exit(main())
