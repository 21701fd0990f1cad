"""
Pre-training dataset of (q, qdot, xdot) samples (Section 4) and its file.

File format (numpy ``.npz``, no pickled objects): ``format`` =
``dlc_ros.jacobian_dataset``, ``version`` = 1, ``q`` (S, m) rad,
``qdot`` (S, m) rad/s, ``xdot`` (S, p) m/s, ``metadata`` JSON text.  A file
of another format or version, with inconsistent shapes or non-finite values
is refused with a DatasetFileError naming the file and the problem.

Helpers here are pure functions of arrays; collecting the samples (from the
simulator or a robot) is the caller's job.
"""

from collections import namedtuple
import json
import os

import numpy as np

FORMAT = 'dlc_ros.jacobian_dataset'
VERSION = 1

#: q (S, m) rad, qdot (S, m) rad/s, xdot (S, p) m/s.
Dataset = namedtuple('Dataset', 'q qdot xdot')


class DatasetFileError(ValueError):
    """A dataset file or array set is unreadable or inconsistent."""


def make_dataset(q, qdot, xdot):
    """Return a checked Dataset (float arrays; shapes (S, m), (S, m), (S, p), all finite)."""
    q, qdot, xdot = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (q, qdot, xdot))
    if q.shape != qdot.shape or q.shape[0] != xdot.shape[0] or q.shape[0] == 0:
        raise DatasetFileError(f'inconsistent dataset shapes q {q.shape}, qdot {qdot.shape}, '
                               f'xdot {xdot.shape} (want (S, m), (S, m), (S, p), S >= 1)')
    for name, a in (('q', q), ('qdot', qdot), ('xdot', xdot)):
        if not np.all(np.isfinite(a)):
            raise DatasetFileError(f'dataset array {name} has non-finite values')
    return Dataset(q, qdot, xdot)


def dataset_from_time_series(t, q, x):
    """
    Return a Dataset from sampled q(t) (T, m) and x(t) (T, p) at times t (T,).

    Velocities by central differences at the interior samples (non-uniform
    spacing allowed), q at the same samples: S = T - 2.
    """
    t = np.asarray(t, dtype=float)
    q, x = np.asarray(q, dtype=float), np.asarray(x, dtype=float)
    if t.ndim != 1 or len(t) < 3 or len(q) != len(t) or len(x) != len(t):
        raise DatasetFileError('need t (T,), q (T, m), x (T, p) with T >= 3')
    if np.any(np.diff(t) <= 0.0):
        raise DatasetFileError('times t must be strictly increasing')
    span = (t[2:] - t[:-2])[:, None]
    return make_dataset(q[1:-1], (q[2:] - q[:-2]) / span, (x[2:] - x[:-2]) / span)


def save_dataset(path, dataset, metadata=None):
    """Write a Dataset to ``path`` (.npz); return the path."""
    path = os.fspath(path)
    ds = make_dataset(*dataset)
    tmp = path + '.tmp.npz'
    np.savez(tmp, format=np.array(FORMAT), version=np.array(VERSION), q=ds.q, qdot=ds.qdot,
             xdot=ds.xdot, metadata=np.array(json.dumps(metadata or {})))
    os.replace(tmp, path)
    return path


def load_dataset(path):
    """Return (Dataset, metadata dict) from a dataset file, refusing bad files clearly."""
    path = os.fspath(path)
    try:
        with np.load(path, allow_pickle=False) as f:
            data = {k: f[k] for k in f.files}
    except Exception as exc:  # noqa: B902 - any read failure means the same to the user
        raise DatasetFileError(f'{path}: not a readable .npz dataset ({exc})') from exc
    if str(data.get('format', '')) != FORMAT:
        raise DatasetFileError(f'{path}: format {str(data.get("format", ""))!r} is not '
                               f'{FORMAT!r}')
    version = int(data['version']) if 'version' in data else None
    if version != VERSION:
        raise DatasetFileError(f'{path}: version {version} is not supported '
                               f'(this build reads version {VERSION})')
    try:
        ds = make_dataset(data['q'], data['qdot'], data['xdot'])
    except KeyError as exc:
        raise DatasetFileError(f'{path}: missing array {exc}') from exc
    except DatasetFileError as exc:
        raise DatasetFileError(f'{path}: {exc}') from exc
    return ds, json.loads(str(data.get('metadata', '{}')))
