"""
Run metrics of the paper's experiment as pure functions of numpy arrays.

Δx = x − x_d is the tracking error (paper, Section 2: the region error of
eq16 is built from it with bound b; Section 4 reports its convergence to the
region |Δx_i| ≤ b_i), Δx̂_l = x − x̂_l the estimated error of module l (eq1).
Every function takes times ``t`` of shape (N,) in seconds and errors of
shape (N, 3) in metres; nothing here reads files or imports rclpy.

Command smoothness (:func:`command_stats`): the change of the joint velocity
command between consecutive commands, |q̇_cmd[k] - q̇_cmd[k-1]| (rad/s, norm
over the joints).  A relay such as eq16a's k_s Ĵ⁺ sgn(Δx) shows as a change
of the order of 2 k_s |Ĵ⁺| every few steps; a smooth law as a change of the
order of the path's joint acceleration times the period.
"""

import math

import numpy as np

FLAG_NAMES = ('velocity_scaled', 'damped')
FLAG_HINTS = ('clamp', 'saturat', 'scaled', 'limited')


def lap_windows(t_first, t_last, lap_start=None, lap_period=None, laps=None):
    """
    Return the laps as [(start, end), ...] in seconds.

    Lap k covers [lap_start + k·T, lap_start + (k+1)·T).  Without ``laps``
    there are as many as start before ``t_last``.  Without ``lap_period`` the
    run from ``lap_start`` (default ``t_first``) to the end is one lap.
    """
    start = t_first if lap_start is None else float(lap_start)
    if lap_period is None:
        return [(start, max(t_last, start) + 1e-9)]
    period = float(lap_period)
    if not period > 0.0:
        raise ValueError(f'lap period must be > 0 s, got {period}')
    if laps is None:
        laps = max(1, math.ceil((t_last - start) / period - 1e-9))
    return [(start + k * period, start + (k + 1) * period) for k in range(int(laps))]


def in_window(t, window):
    """Boolean mask (N,) of the samples with start <= t < end."""
    return (t >= window[0]) & (t < window[1])


def error_stats(dx, bound):
    """
    Summarise tracking errors ``dx`` (N, 3) against the region bound ``b``.

    Returns samples, RMS and max of |Δx| (m), per-axis RMS and max |Δx_i|
    (m), and the fraction of samples with every |Δx_i| ≤ b, ≤ 1.1 b and ≤ 2b
    (the paper's region; b is the eq16 bound).  Empty input gives None values.
    """
    dx = np.asarray(dx, dtype=float).reshape(-1, 3)
    n = len(dx)
    if n == 0:
        return {'samples': 0, 'rms_norm': None, 'max_norm': None, 'rms_axis': None,
                'max_abs_axis': None, 'frac_within_b': None, 'frac_within_1_1b': None,
                'frac_within_2b': None}
    norm = np.linalg.norm(dx, axis=1)
    worst = np.max(np.abs(dx), axis=1)
    return {
        'samples': n,
        'rms_norm': float(np.sqrt(np.mean(norm ** 2))),
        'max_norm': float(np.max(norm)),
        'rms_axis': np.sqrt(np.mean(dx ** 2, axis=0)).tolist(),
        'max_abs_axis': np.max(np.abs(dx), axis=0).tolist(),
        'frac_within_b': float(np.mean(worst <= bound)),
        'frac_within_1_1b': float(np.mean(worst <= 1.1 * bound)),
        'frac_within_2b': float(np.mean(worst <= 2.0 * bound)),
    }


def module_stats(e):
    """RMS of |Δx̂_l| and per axis (m) for one module's estimated errors (N, 3)."""
    e = np.asarray(e, dtype=float).reshape(-1, 3)
    if len(e) == 0:
        return {'samples': 0, 'rms_norm': None, 'rms_axis': None}
    return {'samples': len(e),
            'rms_norm': float(np.sqrt(np.mean(np.sum(e ** 2, axis=1)))),
            'rms_axis': np.sqrt(np.mean(e ** 2, axis=0)).tolist()}


def command_stats(cmd):
    """
    Summarise joint velocity commands ``cmd`` (N, n) rad/s, in the order sent.

    Returns samples, ``rms_change`` and ``max_change`` of the norm of the
    change between consecutive commands (rad/s per command), the same per
    joint (``rms_change_joint``, ``max_change_joint``), ``sign_flip_fraction``
    (share of consecutive changes, per joint with a change, that reverse the
    previous change: about 1 for a relay flipping every step) and ``rms_norm``
    of the command itself.  Fewer than 2 commands give None changes.
    """
    cmd = np.asarray(cmd, dtype=float)
    cmd = cmd.reshape(len(cmd), -1) if cmd.size else np.zeros((0, 0))
    n = len(cmd)
    out = {'samples': n, 'rms_change': None, 'max_change': None, 'rms_change_joint': None,
           'max_change_joint': None, 'sign_flip_fraction': None,
           'rms_norm': float(np.sqrt(np.mean(np.sum(cmd ** 2, axis=1)))) if n else None}
    if n < 2:
        return out
    d = np.diff(cmd, axis=0)
    norm = np.linalg.norm(d, axis=1)
    prod = d[1:] * d[:-1]
    moved = prod != 0.0
    out.update(rms_change=float(np.sqrt(np.mean(norm ** 2))), max_change=float(norm.max()),
               rms_change_joint=np.sqrt(np.mean(d ** 2, axis=0)).tolist(),
               max_change_joint=np.max(np.abs(d), axis=0).tolist(),
               sign_flip_fraction=float(np.mean(prod[moved] < 0.0)) if moved.any() else 0.0)
    return out


def flag_labels(labels):
    """Pick the learning_state labels that are clamp/saturation flags, by name."""
    return sorted(lb for lb in labels
                  if lb in FLAG_NAMES or any(h in lb.lower() for h in FLAG_HINTS))


def flag_count(values, threshold=0.5):
    """Count the samples whose flag value exceeds ``threshold`` (flags are 0/1)."""
    return int(np.count_nonzero(np.asarray(values, dtype=float) > threshold))


def window_metrics(window, tracking, estimated, flags, bound, commands=None):
    """
    Metrics of one lap.

    ``tracking`` = (t (N,), dx (N, 3)); ``estimated`` = {l: (t, e)};
    ``flags`` = {label: (t, values)}; ``commands`` = (t (K,), q̇_cmd (K, n))
    or None (then no 'command' entry).
    """
    t, dx = tracking
    out = {'t_start': float(window[0]), 't_end': float(window[1]),
           'tracking': error_stats(np.asarray(dx)[in_window(t, window)], bound),
           'estimated': {}, 'saturation': {}}
    for module, (te, e) in sorted(estimated.items()):
        out['estimated'][f'l{module}'] = module_stats(np.asarray(e)[in_window(te, window)])
    for label, (tf, values) in sorted(flags.items()):
        out['saturation'][label] = flag_count(np.asarray(values)[in_window(tf, window)])
    if flags:
        first = next(iter(flags.values()))
        out['saturation_samples'] = int(np.count_nonzero(in_window(first[0], window)))
    if commands is not None:
        tc, values = commands
        out['command'] = command_stats(np.asarray(values)[in_window(np.asarray(tc), window)])
    return out


def compute_metrics(tracking, estimated, flags, windows, bound, commands=None):
    """
    Return {'laps': [...], 'overall': {...}} for the given lap windows.

    Inputs as in :func:`window_metrics`; ``overall`` covers every sample.
    """
    laps = []
    for index, window in enumerate(windows, start=1):
        lap = window_metrics(window, tracking, estimated, flags, bound, commands)
        lap['lap'] = index
        laps.append(lap)
    times = [np.asarray(tracking[0], dtype=float)]
    times += [np.asarray(te, dtype=float) for te, _ in estimated.values()]
    times += [np.asarray(tf, dtype=float) for tf, _ in flags.values()]
    t = np.concatenate(times) if times else np.zeros(0)
    whole = (float(t.min()), float(t.max()) + 1e-9) if len(t) else (0.0, 0.0)
    return {'laps': laps,
            'overall': window_metrics(whole, tracking, estimated, flags, bound, commands)}
