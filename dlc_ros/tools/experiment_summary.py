"""
Summary of experiment runs: one row per variant, the printed table, summary.json.

A row holds the last lap's tracking figures from the report (RMS and max of
|Δx|, fractions within b and 2b of the region bound of eq16), the estimated
error RMS of every module Δx̂_l = x - x̂_l (eq1) over the approach (trajectory
start to the first lap), the first and the last lap, the last lap's joint
velocity command smoothness (report.metrics.command_stats) and the timing.
"""

import json
import os

from dlc_ros.report import metrics
from dlc_ros.report.loader import load_run


def approach_metrics(mcap, start, lap_start, bound):
    """
    Return (metrics of [start, lap_start), first recorded stamps) of a recording.

    Metrics as report.metrics.window_metrics; first stamps (s, sim time) of
    the measured pose and of the tracking error show that the recording
    covers the run from before the trajectory start.
    """
    run = load_run(mcap)
    first = {'pose': float(run.actual.t[0]) if len(run.actual.t) else None,
             'tracking_error': float(run.tracking.t[0]) if len(run.tracking.t) else None}
    return metrics.window_metrics(
        (start, lap_start), (run.tracking.t, run.tracking.v),
        {k: (s.t, s.v) for k, s in run.estimated.items()}, {}, bound), first


def _est(window):
    return {k: v['rms_norm'] for k, v in sorted(window['estimated'].items())}


def row(variant, report, spec, session):
    """Return the summary dict of one variant from its report and session."""
    laps = report['laps']
    last, first = laps[-1], laps[0]
    approach, first_stamps = approach_metrics(spec['mcap'], spec['start'],
                                              spec['lap_start'], report['bound'])
    tr = last['tracking']
    return {
        'variant': variant, 'condition': report.get('condition') or 'ideal',
        'sim_events': session.get('sim_events', []),
        'run_dir': spec['run_dir'], 'laps': len(laps),
        'last_lap': {k: tr[k] for k in ('samples', 'rms_norm', 'max_norm', 'frac_within_b',
                                        'frac_within_1_1b', 'frac_within_2b')},
        'lap_figures': [{k: lap['tracking'][k] for k in ('rms_norm', 'max_norm',
                                                         'frac_within_b', 'frac_within_1_1b')}
                        for lap in laps],
        'first_lap_rms_norm': first['tracking']['rms_norm'],
        'estimated_rms': {'approach': _est(approach), 'first_lap': _est(first),
                          'last_lap': _est(last)},
        'saturation_last_lap': last.get('saturation', {}),
        'command_last_lap': last.get('command'),
        'wall_seconds': session['wall'], 'sim_seconds': session.get('sim_time'),
        'first_recorded_stamps': first_stamps,
        'controller_errors': session.get('controller_errors', []),
        'exit_codes': session.get('exit_codes', {}),
        'figures': [os.path.join(spec['run_dir'], f) for f in report.get('figures', [])],
    }


def _mm(v):
    return '-' if v is None else f'{v * 1e3:.2f}'


def _pct(v):
    return '-' if v is None else f'{v * 100:.1f}'


def lap_lines(rows):
    """Return the printed learning curves: RMS, max and share within 1.1 b of every lap."""
    lines = ['per lap: RMS / max |dx| mm, share of the lap with every axis within 1.1 b']
    for r in rows:
        cells = [f'lap {k}: {_mm(f["rms_norm"])} / {_mm(f["max_norm"])}, '
                 f'{_pct(f["frac_within_1_1b"])} %'
                 for k, f in enumerate(r.get('lap_figures', []), start=1)]
        lines.append(f'{r["variant"]:<9} ' + ('; '.join(cells) or '-'))
    return '\n'.join(lines)


def table(rows):
    """Return the printed summary: the last lap of every variant, then every lap."""
    modules = sorted({m for r in rows for m in r['estimated_rms']['last_lap']})
    head = (f'{"variant":<9} {"RMS|dx| mm":>10} {"max mm":>7} {"in b %":>7} {"in 2b %":>8} '
            + ' '.join(f'{"est " + m + " mm":>16}' for m in modules) + f' {"wall s":>7}')
    lines = ['last lap (estimated errors: approach -> last lap)', head, '-' * len(head)]
    conds = sorted({r.get('condition') or 'ideal' for r in rows})
    if conds != ['ideal']:
        lines.insert(0, f'condition: {", ".join(conds)} (docs/sensing.md)')
    for r in rows:
        t = r['last_lap']
        est = ' '.join(f'{_mm(r["estimated_rms"]["approach"].get(m)) + " -> " + _mm(r["estimated_rms"]["last_lap"].get(m)):>16}'  # noqa: E501
                       for m in modules)
        lines.append(f'{r["variant"]:<9} {_mm(t["rms_norm"]):>10} {_mm(t["max_norm"]):>7} '
                     f'{_pct(t["frac_within_b"]):>7} {_pct(t["frac_within_2b"]):>8} {est} '
                     f'{r["wall_seconds"]:>7.1f}')
    return '\n'.join(lines) + '\n' + lap_lines(rows) + command_lines(rows)


def command_lines(rows):
    """Return the printed command smoothness of the last lap (report.metrics.command_stats)."""
    lines = []
    for r in rows:
        c = r.get('command_last_lap')
        if c and c.get('rms_change') is not None:
            lines.append(f'{r["variant"]:<9} last lap: joint velocity command change per step '
                         f'RMS {c["rms_change"]:.4f} rad/s, max {c["max_change"]:.4f} rad/s, '
                         f'sign flips {c["sign_flip_fraction"]:.0%}')
    return ''.join('\n' + line for line in lines)


def write(out_dir, rows, wall, options):
    """Write out_dir/summary.json (rows, total wall time, command-line options)."""
    path = os.path.join(out_dir, 'summary.json')
    with open(path, 'w', encoding='utf-8') as stream:
        json.dump({'options': options, 'wall_seconds': wall, 'variants': rows}, stream,
                  indent=2)
    return path
