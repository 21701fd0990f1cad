"""
Gain sweep (benchmark ``sweep``): learning gain x leakage x prior x trajectory x controller.

Every point of the grid is one closed-loop run of
:func:`dlc_ros.bench.tracking.run_one` (in-process MuJoCo UR5e, 500 Hz)
with all four alpha_* set to ``alpha`` and all four beta_* to ``beta`` on
top of the experiment's settings (roster.configs), for each pre-training
seed (the prior: samples and training order), trajectory and controller.
``deep_tracking`` (estimated-error modules on, eq9a/eq10a) against
``A5_tracking_only`` (the same network and prior, modules off) measures what
the modules add; ``deep_region`` sweeps the region variant.  Optionally a
poor prior (:data:`PRIORS`) repeats the grid from a weaker pre-training.

Runs go to a process pool (``workers``, default 2, each at ``nice`` +10).
Outputs (:func:`write`): ``sweep.json`` (every run, the aggregate, the
chosen gains), ``sweep.md`` (tables) and ``sweep_heatmap.png`` (worst
last-lap RMS over seeds per alpha x beta cell, one panel per controller and
trajectory), ``sweep_laps.png`` (RMS per lap at the chosen gains).

Sensing conditions (``sensing``, dlc_ros.bench.conditions, e.g. ideal and
camera) are one more axis: each (trajectory, condition) pair is a column
of the tables and the gain rule, so a default must hold under every
condition swept with the same gains (issue 14).

Gain rule (:func:`choose`): among the cells where no run of that
controller diverged or reported ERROR on any trajectory and condition,
take the one whose worst case -- the largest last-lap RMS over all seeds,
trajectories and conditions -- is smallest; ties by the mean.  So a
default must be good everywhere, not only on the lemniscate.
"""

import concurrent.futures
import itertools
import json
import os

import numpy as np

from dlc_ros.bench import conditions, tracking
from dlc_ros.bench.pretrained import pretrained_weights
from dlc_ros.bench.roster import configs
from dlc_ros.bench.table import render

#: Named pre-training settings (bench.pretrained.DEFAULTS changes).
PRIORS = {'default': {}, 'poor': {'samples': 300, 'epochs': 30}}

ALPHAS = (64.0, 256.0, 1024.0)
BETAS = (0.001, 0.01)
SEEDS = (0, 1, 2)
TRAJECTORIES = ('lemniscate', 'circle', 'lissajous')
CONTROLLERS = ('deep_tracking', 'A5_tracking_only')
_NAMES = ('module_input', 'module_output', 'tracking_input', 'tracking_output')


def gain_overrides(alpha, beta, extra=None):
    """Return ControllerConfig overrides setting every alpha_* and beta_*."""
    out = {f'alpha_{n}': float(alpha) for n in _NAMES}
    out.update({f'beta_{n}': float(beta) for n in _NAMES})
    out.update(extra or {})
    return out


def _job(args):
    name, kind, alpha, beta, seed, prior, laps, period, extra = args[:9]
    condition = args[9] if len(args) > 9 else 'ideal'
    try:
        os.nice(max(0, 10 - os.nice(0)))         # nice 10 (not more if the parent already is)
    except OSError:
        pass
    row = tracking.run_one(name, kind, laps=laps, lap_period=period, log=lambda *_: None,
                           deep_overrides=gain_overrides(alpha, beta, extra), seed=seed,
                           prior=PRIORS[prior], condition=condition)
    row.update(alpha=alpha, beta=beta, prior_name=prior)
    return row


def jobs(controllers=CONTROLLERS, trajectories=TRAJECTORIES, alphas=ALPHAS, betas=BETAS,
         seeds=SEEDS, priors=('default',), laps=3, lap_period=None, extra=None,
         sensing=('ideal',)):
    """Return the job tuples of the grid, in a fixed order (sensing: bench.conditions)."""
    for c in sensing:
        conditions.get(c)
    for p in priors:
        if p not in PRIORS:
            raise ValueError(f'unknown prior {p!r}; choose from {list(PRIORS)}')
    for k in trajectories:
        if k not in tracking.KINDS:
            raise ValueError(f'unknown trajectory {k!r}; choose from {list(tracking.KINDS)}')
    return [(name, kind, float(a), float(b), int(s), p, laps, lap_period, extra, c)
            for p, name, kind, c, a, b, s in itertools.product(
                priors, controllers, trajectories, sensing, alphas, betas, seeds)]


def run(job_list, workers=2, log=print, partial=None):
    """
    Run every job in a process pool of ``workers``; return the rows in job order.

    partial: a file that gets each finished row as one JSON line (progress
    of a long sweep survives an interruption).
    """
    config = configs()[1]
    for prior in sorted({j[5] for j in job_list}):      # pre-train (cached) once, here
        for seed in sorted({j[4] for j in job_list}):
            pretrained_weights(config, log=log, **dict(PRIORS[prior], seed=seed))
    log(f'{len(job_list)} runs on {workers} worker(s) (load average '
        f'{", ".join(f"{v:.1f}" for v in os.getloadavg())})')
    rows = [None] * len(job_list)
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers) as pool:
        futures = {pool.submit(_job, job): i for i, job in enumerate(job_list)}
        for k, fut in enumerate(concurrent.futures.as_completed(futures), 1):
            i = futures[fut]
            row = rows[i] = fut.result()
            if partial:
                with open(partial, 'a') as f:
                    f.write(json.dumps(row, default=float) + '\n')
            log(f'  [{k}/{len(job_list)}] {row["controller"]:16s} {_kind(row):17s} '
                f'alpha {row["alpha"]:g} beta {row["beta"]:g} seed {row["seed"]} '
                f'{row["prior_name"]}: laps rms {_laps(row["lap_rms_mm"])} mm'
                f'{" DIVERGED" if row["diverged"] else ""}'
                f'{" ERROR " + row["first_error"] if row["error_steps"] else ""}'
                f' ({row["wall_s"]:.0f} s)')
    return rows


def read_rows(paths):
    """Return the rows of earlier sweeps' sweep_rows.jsonl files (one JSON row per line)."""
    rows = []
    for path in paths:
        with open(path) as f:
            rows += [json.loads(line) for line in f if line.strip()]
    return rows


def _bad(row):
    return row['diverged'] or row['error_steps'] > 0 or row['last_lap_rms_mm'] is None


def aggregate(rows):
    """Return {(prior, controller, trajectory, alpha, beta): summary over seeds}."""
    groups = {}
    for r in rows:
        key = (r['prior_name'], r['controller'], _kind(r), r['alpha'], r['beta'])
        groups.setdefault(key, []).append(r)
    out = {}
    for key, runs in groups.items():
        good = [r for r in runs if not _bad(r)]
        last = [r['last_lap_rms_mm'] for r in good]
        first = [r['lap_rms_mm'][0] for r in runs if r['lap_rms_mm'][0] is not None]
        reach = [r['reach_1mm_s'] for r in runs]
        laps = np.array([[np.nan if v is None else v for v in r['lap_rms_mm']] for r in runs])
        out[key] = dict(
            seeds=len(runs), bad=len(runs) - len(good),
            last_rms_mean=_mean(last), last_rms_worst=max(last) if len(good) == len(runs)
            else None,
            last_max_worst=max((r['last_lap_max_mm'] for r in good), default=None)
            if len(good) == len(runs) else None,
            first_rms_mean=_mean(first),
            reach_1mm_mean=_mean([v for v in reach if v is not None])
            if all(v is not None for v in reach) else None,
            reach_1mm_runs=sum(v is not None for v in reach),
            lap_rms_mean=[None if np.all(np.isnan(c)) else float(np.nanmean(c))
                          for c in laps.T],
            first_error=next((r['first_error'] for r in runs if r['first_error']), ''))
    return out


def cells(agg, prior, controller):
    """Return the sorted (alpha, beta) cells present for prior and controller."""
    return sorted({(k[3], k[4]) for k in agg if k[0] == prior and k[1] == controller})


def _kind(row):
    """Return the column of ``row``: its trajectory, with its sensing condition if not ideal."""
    cond = row.get('condition', 'ideal')
    return row['trajectory'] if cond == 'ideal' else f'{row["trajectory"]} {cond}'


def trajectories_of(agg):
    """Return the columns (trajectory [condition]) present in agg, in sweep order."""
    kinds = {k[2] for k in agg}
    order = [f'{k} {c}' if c != 'ideal' else k for k in tracking.KINDS
             for c in conditions.NAMES]
    return [k for k in order if k in kinds]


def choose(agg, controller, prior='default'):
    """
    Return (best (alpha, beta) or None, ranking list) by the gain rule.

    Ranking entries: (alpha, beta, worst last-lap RMS mm or None, mean).
    """
    kinds = trajectories_of(agg)
    ranking = []
    for a, b in cells(agg, prior, controller):
        sums = [agg.get((prior, controller, k, a, b)) for k in kinds]
        if any(s is None or s['bad'] or s['last_rms_worst'] is None for s in sums):
            ranking.append((a, b, None, None))
            continue
        ranking.append((a, b, max(s['last_rms_worst'] for s in sums),
                        float(np.mean([s['last_rms_mean'] for s in sums]))))
    ranking.sort(key=lambda r: (r[2] is None, r[2] or 0.0, r[3] or 0.0))
    best = (ranking[0][0], ranking[0][1]) if ranking and ranking[0][2] is not None else None
    return best, ranking


def tables(agg):
    """Return the Markdown tables of the sweep (one per prior and controller)."""
    texts = []
    kinds = trajectories_of(agg)
    for prior in sorted({k[0] for k in agg}):
        for ctrl in sorted({k[1] for k in agg if k[0] == prior}):
            rows = []
            for a, b in cells(agg, prior, ctrl):
                row = [f'{a:g}', f'{b:g}']
                for kind in kinds:
                    s = agg.get((prior, ctrl, kind, a, b))
                    row.append(_cell(s))
                rows.append(row)
            texts.append(
                f'{ctrl}, prior {prior}: last-lap RMS mm mean [worst seed] / first-lap RMS mm / '
                f'time to 1 mm s (mean; "-" if a seed never reached it)\n\n'
                + render(('alpha', 'beta', *kinds), rows, ('s',) * (2 + len(kinds))))
    return '\n\n'.join(texts)


def _cell(s):
    if s is None:
        return 'n/a'
    if s['bad'] == s['seeds']:
        return f'failed {s["bad"]}/{s["seeds"]}'
    text = (f'{_g(s["last_rms_mean"])} [{_g(s["last_rms_worst"])}] / {_g(s["first_rms_mean"])}'
            f' / {_g(s["reach_1mm_mean"], "-")}')
    if s['bad']:
        text += f' ({s["bad"]}/{s["seeds"]} failed)'
    return text


def heatmap(agg, path):
    """Write the heat map: worst-seed last-lap RMS (log colour) per alpha x beta cell."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    panels = sorted({(k[0], k[1]) for k in agg})
    kinds = trajectories_of(agg)
    fig, axes = plt.subplots(len(panels), len(kinds), squeeze=False, constrained_layout=True,
                             figsize=(4.2 * len(kinds), 3.6 * len(panels)))
    for (prior, ctrl), row_axes in zip(panels, axes):
        cs = cells(agg, prior, ctrl)
        alphas = sorted({a for a, _ in cs})
        betas = sorted({b for _, b in cs})
        for ax, kind in zip(row_axes, kinds):
            grid = np.full((len(alphas), len(betas)), np.nan)
            for i, a in enumerate(alphas):
                for j, b in enumerate(betas):
                    s = agg.get((prior, ctrl, kind, a, b))
                    if s and s['last_rms_worst'] is not None:
                        grid[i, j] = s['last_rms_worst']
            im = ax.imshow(np.log10(grid), origin='lower', cmap='viridis_r', vmin=-2, vmax=1.5,
                           aspect='auto')
            for i in range(len(alphas)):
                for j in range(len(betas)):
                    v = grid[i, j]
                    ax.text(j, i, 'fail' if np.isnan(v) else f'{v:.2g}', ha='center',
                            va='center', fontsize=8, color='red' if np.isnan(v) else 'white')
            ax.set_xticks(range(len(betas)))
            ax.set_xticklabels([f'{b:g}' for b in betas])
            ax.set_yticks(range(len(alphas)))
            ax.set_yticklabels([f'{a:g}' for a in alphas])
            ax.set_xlabel('beta (all four)')
            ax.set_ylabel('alpha (all four)')
            ax.set_title(f'{ctrl} ({prior})\n{kind}', fontsize=9)
    fig.colorbar(im, ax=axes, shrink=0.8, label='log10 worst-seed last-lap RMS (mm)')
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def lap_plot(agg, chosen, path):
    """Write the learning curves (mean RMS per lap) of every controller at ``chosen`` gains."""
    from dlc_ros.report.figures import plot_lap_curves
    panels = {kind: [(f'{ctrl} ({prior}) a={a:g} b={b:g}', s['lap_rms_mean'])
                     for (prior, ctrl, k, a, b), s in sorted(agg.items())
                     if k == kind and chosen.get(ctrl) == (a, b)]
              for kind in trajectories_of(agg)}
    return plot_lap_curves(panels, path, 'RMS |dx| per lap, mean over seeds (mm)')


def write(rows, out_dir, command=''):
    """Write sweep.json, sweep.md and the figures to out_dir; return (paths, summary text)."""
    os.makedirs(out_dir, exist_ok=True)
    agg = aggregate(rows)
    chosen, rankings = {}, {}
    for prior, ctrl in sorted({(k[0], k[1]) for k in agg}):
        best, ranking = choose(agg, ctrl, prior)
        rankings[f'{ctrl}/{prior}'] = ranking
        if prior == 'default' and best:
            chosen[ctrl] = best
    text = tables(agg)
    rule = ['Gain rule: no failed run on any trajectory, then the smallest worst-case '
            '(max over seeds and trajectories) last-lap RMS.']
    for key, ranking in rankings.items():
        top = [f'alpha {a:g} beta {b:g}: worst {_g(w)} mm, mean {_g(m)} mm'
               for a, b, w, m in ranking[:3]]
        rule.append(f'- {key}: ' + ('; '.join(top) if top else 'no cell'))
    text = '\n'.join(rule) + '\n\n' + text
    paths = {'json': os.path.join(out_dir, 'sweep.json'),
             'table': os.path.join(out_dir, 'sweep.md'),
             'heatmap': os.path.join(out_dir, 'sweep_heatmap.png'),
             'laps': os.path.join(out_dir, 'sweep_laps.png')}
    with open(paths['json'], 'w') as f:
        json.dump({'command': command, 'rows': rows, 'chosen': {k: list(v) for k, v in
                                                                chosen.items()},
                   'rankings': rankings,
                   'aggregate': [dict(prior=k[0], controller=k[1], trajectory=k[2],
                                      alpha=k[3], beta=k[4], **v) for k, v in agg.items()]},
                  f, indent=1, default=float)
    with open(paths['table'], 'w') as f:
        f.write((f'Command: `{command}`\n\n' if command else '') + text + '\n')
    heatmap(agg, paths['heatmap'])
    lap_plot(agg, chosen, paths['laps'])
    return paths, text


def _mean(values):
    vals = [v for v in values if v is not None]
    return float(np.mean(vals)) if vals else None


def _g(v, none='n/a'):
    return none if v is None else f'{v:.3g}'


def _laps(values):
    return '[' + ', '.join(_g(v) for v in values) + ']'
