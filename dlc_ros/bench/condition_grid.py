"""
Every controller under every sensing condition (benchmark ``--condition``).

Runs :func:`dlc_ros.bench.tracking.run_one` for each condition
(dlc_ros.bench.conditions) x trajectory x controller x seed in a process
pool, then aggregates the last-lap RMS over seeds into a table (one per
trajectory, conditions as columns) and one figure comparing the controllers
per condition.  The deep controllers get the same settings in every
condition (``deep_overrides``, no per-condition tuning).
"""

import concurrent.futures
import json
import os

import numpy as np

from dlc_ros.bench import conditions, tracking
from dlc_ros.bench.pretrained import pretrained_weights
from dlc_ros.bench.roster import configs
from dlc_ros.bench.table import render


def _job(args):
    from dlc_ros.experiment_config import gains
    name, kind, cond, seed, laps, lap_period, overrides, clock = args
    region, tracking_config = configs(overrides)  # read now: the gains this run used
    row = tracking.run_one(name, kind, laps=laps, lap_period=lap_period,
                           log=lambda *_: None, deep_overrides=overrides, condition=cond,
                           seed=seed, kp_ramp_start=clock)
    row['deep_gains'] = {'region': gains(region), 'tracking': gains(tracking_config),
                         'weight_step': tracking_config.weight_step,
                         'weight_rate_limit': tracking_config.weight_rate_limit}
    return row


#: Controllers whose run does not depend on the seed when the sensor is exact (no
#: noise): no seeded prior (A0 is told J, A4 starts from the true J at home).
SEED_FREE = ('A0_known_jacobian', 'A4_broyden', 'A4_rls')


def seed_free(name, cond):
    """Tell whether controller ``name`` gives the same run for every seed under ``cond``."""
    c = conditions.get(cond)
    return name in SEED_FREE and not c.sensor.get('pose_noise_std')


def run(controllers, trajectories, condition_names, seeds, laps=3, quick=False,
        deep_overrides=None, workers=2, log=print, checkpoint=None,
        kp_ramp_start=tracking.DEFAULT_KP_RAMP_START):
    """
    Return the list of run dicts of the whole grid (seeds: an iterable of ints).

    Jobs run in the order of ``condition_names``.  A seed-free run (see
    :func:`seed_free`) runs once and its row is copied to the other seeds
    (``copied_from_seed``).  ``checkpoint``: a JSON-lines file every finished
    row is appended to; rows already in it are not run again (resume; the key
    does not hold the clock: use one checkpoint per ``kp_ramp_start``).
    ``kp_ramp_start``: the k_p ramp clock of every run (bench.tracking; the
    benchmark's ``--kp-ramp-start``, which the grid ignored before 17 Dec).
    """
    for name in condition_names:
        conditions.get(name)  # refuse an unknown condition before any work
    config = configs(deep_overrides)[1]
    for seed in seeds:  # pre-train (cached) here, not in racing workers
        pretrained_weights(config, log=log, seed=seed)
    seeds = list(seeds)
    jobs, copies = [], []
    for cond in condition_names:
        for kind in trajectories:
            period = (8.0 if kind.startswith('lemniscate') else 5.0) if quick else None
            for name in controllers:
                for seed in seeds:
                    key = (name, kind, cond, seed)
                    if seed != seeds[0] and seed_free(name, cond):
                        copies.append(key)
                        continue
                    jobs.append((name, kind, cond, seed, laps, period, deep_overrides,
                                 kp_ramp_start))
    done = _read_checkpoint(checkpoint)
    todo = [j for j in jobs if j[:4] not in done]
    log(f'{len(jobs)} runs ({len(todo)} to do, {len(copies)} seed-free copies) on '
        f'{workers} worker(s) (load average '
        f'{", ".join(f"{v:.1f}" for v in os.getloadavg())})')
    rows = [done[j[:4]] for j in jobs if j[:4] in done]
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers) as pool:
        futures = {pool.submit(_job, job): job for job in todo}
        for k, fut in enumerate(concurrent.futures.as_completed(futures), 1):
            row = fut.result()
            rows.append(row)
            if checkpoint:
                with open(checkpoint, 'a', encoding='utf-8') as stream:
                    stream.write(json.dumps(row, default=float) + '\n')
            log(f'  [{k}/{len(todo)}] {row["condition"]:11s} {row["trajectory"]:10s} '
                f'{row["controller"]:20s} seed {row["seed"]}: last-lap rms '
                f'{_fmt(row["last_lap_rms_mm"])} mm, command change rms '
                f'{_fmt(row.get("last_lap_cmd_change_rms"), 4)} rad/s{_flags(row)} '
                f'({row["wall_s"]:.0f} s)')
    by_key = {(r['controller'], r['trajectory'], r['condition'], r['seed']): r for r in rows}
    for name, kind, cond, seed in copies:
        row = dict(by_key[(name, kind, cond, seeds[0])], seed=seed, copied_from_seed=seeds[0])
        rows.append(row)
    order = {j[:4]: i for i, j in enumerate(jobs)}
    order.update({c: order[c[:3] + (seeds[0],)] for c in copies})
    rows.sort(key=lambda r: (order[(r['controller'], r['trajectory'], r['condition'],
                                    r['seed'])], r['seed']))
    return rows


def _read_checkpoint(path):
    """Return {(controller, trajectory, condition, seed): row} of a JSON-lines checkpoint."""
    done = {}
    if path and os.path.exists(path):
        with open(path, encoding='utf-8') as stream:
            for line in stream:
                if line.strip():
                    r = json.loads(line)
                    done[(r['controller'], r['trajectory'], r['condition'], r['seed'])] = r
    return done


def aggregate(rows):
    """Return {(trajectory, condition, controller): summary dict} over seeds."""
    groups = {}
    for r in rows:
        groups.setdefault((r['trajectory'], r['condition'], r['controller']), []).append(r)
    out = {}
    for key, runs in groups.items():
        rms = [r['last_lap_rms_mm'] for r in runs if r['last_lap_rms_mm'] is not None]
        out[key] = dict(
            seeds=len(runs), diverged=sum(r['diverged'] for r in runs),
            error_runs=sum(r['error_steps'] > 0 for r in runs),
            rms_mean=float(np.mean(rms)) if rms else None,
            rms_min=float(np.min(rms)) if rms else None,
            rms_max=float(np.max(rms)) if rms else None,
            max_mean=_mean([r['last_lap_max_mm'] for r in runs]),
            cmd_change_rms_max=_max([r.get('last_lap_cmd_change_rms') for r in runs]),
            first_error=next((r['first_error'] for r in runs if r['first_error']), ''))
    return out


def tables(agg, controllers, trajectories, condition_names):
    """Return one Markdown table per trajectory: mean last-lap RMS mm [min-max] over seeds."""
    texts = []
    for kind in trajectories:
        rows = []
        for name in controllers:
            cells = [name]
            for cond in condition_names:
                s = agg.get((kind, cond, name))
                cells.append(_cell(s) if s else 'n/a')
            rows.append(cells)
        texts.append(f'{kind}: last-lap RMS mm, mean [min-max] over seeds\n\n'
                     + render(('controller', *condition_names), rows,
                              ('s',) * (len(condition_names) + 1)))
    return '\n\n'.join(texts)


def compact_table(agg, controllers, trajectories, condition_names):
    """Return one Markdown table: per condition, the mean last-lap RMS mm of each trajectory."""
    rows = []
    for name in controllers:
        cells = [name]
        for cond in condition_names:
            parts = []
            for kind in trajectories:
                s = agg.get((kind, cond, name))
                parts.append('n/a' if not s else _short(s))
            cells.append(' / '.join(parts))
        rows.append(cells)
    kinds = ' / '.join(t[:4] for t in trajectories)
    head = ('controller', *(f'{c} ({kinds})' for c in condition_names))
    return render(head, rows, ('s',) * (len(condition_names) + 1))


def _short(s):
    if s['rms_mean'] is None or s['diverged'] == s['seeds']:
        return 'diverged'
    text = f'{s["rms_mean"]:.3g}'
    bad = max(s['diverged'], s['error_runs'])
    return text + (f' ({bad}/{s["seeds"]} failed)' if bad else '')


def figure(agg, controllers, trajectories, condition_names, path, title=''):
    """Write one figure: grouped bars of mean last-lap RMS (log scale) per condition."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(trajectories), 1, figsize=(12.5, 3.6 * len(trajectories)),
                             squeeze=False)
    width = 0.8 / len(condition_names)
    x = np.arange(len(controllers))
    for ax, kind in zip(axes[:, 0], trajectories):
        for j, cond in enumerate(condition_names):
            means, lo, hi, bad = [], [], [], []
            for name in controllers:
                s = agg.get((kind, cond, name)) or {}
                m = s.get('rms_mean')
                means.append(m if m is not None else np.nan)
                # max(0, .): a mean of equal values can round above their min
                lo.append(max(0.0, m - s['rms_min']) if m is not None else 0.0)
                hi.append(max(0.0, s['rms_max'] - m) if m is not None else 0.0)
                bad.append(bool(s.get('diverged') or s.get('error_runs')))
            pos = x + (j - (len(condition_names) - 1) / 2) * width
            ax.bar(pos, means, width, yerr=[lo, hi], capsize=2, label=cond)
            for p, m, b in zip(pos, means, bad):
                if b:
                    ax.text(p, m if np.isfinite(m) else 1.0, 'x', ha='center', va='bottom',
                            color='red', fontsize=9)
        ax.set_yscale('log')
        ax.set_ylabel('last-lap RMS |dx| (mm)')
        ax.set_title(f'{kind}' + (f' - {title}' if title else ''))
        ax.set_xticks(x)
        ax.set_xticklabels([c.replace('_', '\n', 1) for c in controllers], fontsize=8)
        ax.grid(True, axis='y', which='both', alpha=0.3)
    axes[0, 0].legend(title='condition\n(bars: seed range,\nx: diverged/ERROR)', fontsize=8,
                      loc='upper left', bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _cell(s):
    if s['rms_mean'] is None:
        return f'diverged ({s["diverged"]}/{s["seeds"]})'
    text = f'{s["rms_mean"]:.3g} [{s["rms_min"]:.3g}-{s["rms_max"]:.3g}]'
    if s['diverged']:
        text += f' ({s["diverged"]}/{s["seeds"]} diverged)'
    if s['error_runs']:
        text += f' ({s["error_runs"]}/{s["seeds"]} ERROR)'
    return text


def _flags(row):
    out = ''
    if row['diverged']:
        out += ' DIVERGED'
    if row['error_steps']:
        out += f' ({row["error_steps"]} ERROR steps: {row["first_error"]})'
    return out


def _mean(values):
    vals = [v for v in values if v is not None]
    return float(np.mean(vals)) if vals else None


def _max(values):
    vals = [v for v in values if v is not None]
    return float(np.max(vals)) if vals else None


def _fmt(v, digits=3):
    return 'n/a' if v is None else f'{v:.{digits}f}'
