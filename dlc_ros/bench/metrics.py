"""
Tracking figures of one closed-loop run (issue 8 table columns).

All inputs are per control step, sampled at a fixed period: times t (K,) s
since the run started, tracking errors dx = x - x_d (K, 3) m, measured joint
velocities (K, m) rad/s and the controller's clamp flags (K,) bool, and
optionally the joint velocity commands sent (K, m) rad/s.
"""

import numpy as np

from dlc_ros.report.metrics import command_stats

#: |dx| threshold of the "time to reach" column, m.
REACH_THRESHOLD = 0.002


def tracking_metrics(t, error, qdot, damped, scaled, shape_start, lap_period, laps,
                     threshold=REACH_THRESHOLD, command=None):
    """
    Return a dict of the figures of one run.

    - ``last_lap_rms_mm`` / ``last_lap_max_mm``: RMS and max of |dx| over the
      last lap (shape_start + (laps - 1) T .. shape_start + laps T), mm.
    - ``reach_s``: time after the first lap started at which |dx| first fell
      below ``threshold`` (None if it never did).
    - ``settle_s``: time after the first lap started from which |dx| stayed
      below ``threshold`` to the end (None if it ends above).
    - ``peak_joint_speed``: max |qdot_k| over the whole run, rad/s.
    - ``damped_steps`` / ``scaled_steps``: steps with a damped pseudo-inverse
      or a whole-vector velocity scaling.
    - ``final_mm``: |dx| at the last step, mm; ``finite``: no NaN seen.
    - ``lap_rms_mm`` / ``lap_max_mm``: RMS and max of |dx| of every lap k
      (shape_start + k T .. shape_start + (k + 1) T), mm; None for a lap
      the run did not reach (learning curves, :func:`lap_figures`).
    - ``reach_1mm_s``: as ``reach_s`` for 1 mm.
    - ``last_lap_cmd_change_rms`` / ``last_lap_cmd_change_max``: RMS and max
      over the last lap of |command[k] - command[k-1]| (norm over the joints,
      rad/s per step; report.metrics.command_stats): a relay such as
      eq16a's k_s sgn term shows here (None without ``command``).
    """
    t = np.asarray(t, float)
    norm = np.linalg.norm(np.asarray(error, float), axis=1)
    last0 = shape_start + (laps - 1) * lap_period
    last = (t >= last0 - 1e-9) & (t <= shape_start + laps * lap_period + 1e-9)
    finite = bool(np.all(np.isfinite(norm)))
    lap_norm = norm[last] if np.any(last) else norm[-1:]
    after = (t >= shape_start - 1e-9) & (norm < threshold)
    reach = float(t[np.argmax(after)] - shape_start) if np.any(after) else None
    above = np.flatnonzero((t >= shape_start - 1e-9) & ~(norm < threshold))
    if above.size == 0:
        settle = 0.0
    elif above[-1] + 1 < len(t):
        settle = float(t[above[-1] + 1] - shape_start)
    else:
        settle = None
    laps_fig = lap_figures(t, norm, shape_start, lap_period, laps)
    after_1mm = (t >= shape_start - 1e-9) & (norm < 0.001)
    cmd_rms = cmd_max = None
    if command is not None:
        c = command_stats(np.asarray(command, float)[last])
        cmd_rms, cmd_max = c['rms_change'], c['max_change']
    return {
        'last_lap_cmd_change_rms': cmd_rms,
        'last_lap_cmd_change_max': cmd_max,
        'lap_rms_mm': laps_fig['rms_mm'],
        'lap_max_mm': laps_fig['max_mm'],
        'reach_1mm_s': float(t[np.argmax(after_1mm)] - shape_start)
        if np.any(after_1mm) else None,
        'last_lap_rms_mm': float(np.sqrt(np.mean(lap_norm ** 2)) * 1e3),
        'last_lap_max_mm': float(np.max(lap_norm) * 1e3),
        'reach_s': reach,
        'settle_s': settle,
        'peak_joint_speed': float(np.nanmax(np.abs(qdot))) if len(qdot) else 0.0,
        'damped_steps': int(np.count_nonzero(damped)),
        'scaled_steps': int(np.count_nonzero(scaled)),
        'final_mm': float(norm[-1] * 1e3),
        'finite': finite,
    }


def lap_figures(t, norm, shape_start, lap_period, laps):
    """
    Return {'rms_mm': [...], 'max_mm': [...]} of |dx| (``norm``, m) per lap.

    Lap k covers shape_start + k T <= t < shape_start + (k + 1) T (the last
    lap includes its end point); a lap without samples (the run stopped
    earlier) is None.  A lap with a non-finite sample is NaN.
    """
    t = np.asarray(t, float)
    norm = np.asarray(norm, float)
    rms, mx = [], []
    for k in range(int(laps)):
        lo = shape_start + k * lap_period - 1e-9
        hi = shape_start + (k + 1) * lap_period + (1e-9 if k == laps - 1 else -1e-9)
        sel = norm[(t >= lo) & (t < hi)]
        if sel.size == 0:
            rms.append(None)
            mx.append(None)
            continue
        rms.append(float(np.sqrt(np.mean(sel ** 2)) * 1e3))
        mx.append(float(np.max(sel) * 1e3))
    return {'rms_mm': rms, 'max_mm': mx}


def timing_figures(samples_s):
    """Return {'median_us', 'p99_us', 'n'} of per-call durations in seconds."""
    us = np.asarray(samples_s, float) * 1e6
    return {'median_us': float(np.median(us)), 'p99_us': float(np.percentile(us, 99)),
            'n': int(us.size)}
