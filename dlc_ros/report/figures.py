"""
Figures of the paper's Fig. "Results of region/tracking control" (matplotlib Agg).

One PNG per estimated-error module Δx̂_l = x − x̂_l (eq1), the tracking error
Δx = x − x_d with the ±b region bound of eq16 for region control, the 3-D
path desired vs actual, and all of them in one grid (2x2 for the paper's two
modules).  Inputs are :class:`dlc_ros.report.loader.Series`; errors are
drawn in mm, positions in m, time in s from ``t0``.
"""

import math
import os

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402 - backend must be chosen first
from matplotlib.ticker import MaxNLocator  # noqa: E402

AXES = ('x', 'y', 'z')
COLOURS = ('tab:red', 'tab:green', 'tab:blue')
MAX_POINTS = 20000


def _stride(n):
    return max(1, int(math.ceil(n / MAX_POINTS)))


def plot_errors(ax, series, t0, title, bound=None):
    """Draw the three axes of an error series (m -> mm) against time."""
    s = _stride(len(series))
    t = series.t[::s] - t0
    for i, (name, colour) in enumerate(zip(AXES, COLOURS)):
        ax.plot(t, series.v[::s, i] * 1e3, color=colour, lw=0.8, label=name)
    if bound is not None:
        for sign in (1.0, -1.0):
            ax.axhline(sign * bound * 1e3, color='k', ls='--', lw=0.8,
                       label='±b' if sign > 0 else None)
    ax.set_title(title)
    ax.set_xlabel('time (s)')
    ax.set_ylabel('error (mm)')
    ax.grid(True, alpha=0.3)
    ax.legend(loc='upper right', fontsize='small')


def plot_trajectory(ax, desired, actual):
    """Draw the desired and actual 3-D paths (m) on a 3-D axis."""
    # Actual first so the dashed desired path stays visible on top of it.
    for series, style, label in ((actual, 'tab:orange', 'actual'), (desired, 'k', 'desired')):
        if len(series):
            s = _stride(len(series))
            ax.plot(series.v[::s, 0], series.v[::s, 1], series.v[::s, 2], color=style,
                    ls='--' if label == 'desired' else '-', lw=0.9, label=label)
    ax.set_title('Trajectory tracking in 3D space')
    ax.set_xlabel('x (m)')
    ax.set_ylabel('y (m)')
    ax.set_zlabel('z (m)')
    ax.legend(loc='upper right', fontsize='small')


def _save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_laps(laps, path, title='Error per lap'):
    """
    Write the learning curve: RMS and max |dx| of every lap (report laps), log scale.

    ``laps`` is the report's list of lap metrics; laps without samples are
    left out.  Returns the path.
    """
    k = [lap['lap'] for lap in laps if lap['tracking']['samples']]
    rms = [lap['tracking']['rms_norm'] * 1e3 for lap in laps if lap['tracking']['samples']]
    mx = [lap['tracking']['max_norm'] * 1e3 for lap in laps if lap['tracking']['samples']]
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.semilogy(k, rms, 'o-', label='RMS |dx|')
    ax.semilogy(k, mx, 's--', label='max |dx|')
    ax.set_xlabel('lap')
    ax.set_ylabel('tracking error (mm)')
    ax.set_xticks(k)
    ax.set_title(title)
    ax.grid(True, which='both', alpha=0.3)
    ax.legend()
    return _save(fig, path)


def plot_lap_curves(panels, path, ylabel='RMS |dx| of the lap (mm)'):
    """
    Write learning curves of several runs, one panel per trajectory, log scale.

    ``panels`` maps a panel title to a list of (label, values per lap in mm;
    None where a lap has no figure).  Used by ``benchmark`` (one curve per
    run) and ``benchmark sweep`` (mean over seeds).  Returns the path.
    """
    count = max(1, len(panels))
    fig, axes = plt.subplots(1, count, squeeze=False, figsize=(4.5 * count, 3.6))
    for ax, (title, curves) in zip(axes[0], panels.items()):
        for label, values in curves:
            y = [math.nan if v is None else v for v in values]
            ax.semilogy(range(1, len(y) + 1), y, 'o-', label=label)
        ax.set_title(title)
        ax.set_xlabel('lap')
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # laps are whole numbers
        ax.set_ylabel(ylabel)
        ax.grid(True, which='both', alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def write_figures(run, out_dir, t0, bound=None, title='Results'):
    """
    Write every figure of ``run`` (a RunData) into ``out_dir``; return the paths.

    ``bound`` (m) draws the ±b lines on the tracking error (region control).
    """
    os.makedirs(out_dir, exist_ok=True)
    paths = []
    panels = []
    for module, series in sorted(run.estimated.items()):
        name = f'Estimated error for modular learning system {module}'
        panels.append((f'estimated_error_l{module}', series, name, None))
    panels.append(('tracking_error', run.tracking, 'Tracking error', bound))
    for stem, series, name, b in panels:
        fig, ax = plt.subplots(figsize=(6, 4))
        plot_errors(ax, series, t0, name, b)
        paths.append(_save(fig, os.path.join(out_dir, stem + '.png')))
    fig = plt.figure(figsize=(6, 5))
    plot_trajectory(fig.add_subplot(projection='3d'), run.desired, run.actual)
    paths.append(_save(fig, os.path.join(out_dir, 'trajectory_3d.png')))

    count = len(panels) + 1
    cols = 2
    rows = int(math.ceil(count / cols))
    fig = plt.figure(figsize=(12, 4.5 * rows))
    for index, (_, series, name, b) in enumerate(panels, start=1):
        plot_errors(fig.add_subplot(rows, cols, index), series, t0, name, b)
    plot_trajectory(fig.add_subplot(rows, cols, count, projection='3d'), run.desired,
                    run.actual)
    fig.suptitle(title)
    paths.append(_save(fig, os.path.join(out_dir, 'results.png')))
    return paths
