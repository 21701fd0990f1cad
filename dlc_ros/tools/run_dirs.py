"""
Run folders of ``experiment``: a new ``runs/<UTC time>`` each run, ``runs/latest`` links to it.

Old runs are kept.  The pre-trained weights of the previous run
(``latest/pretrained.npz``) are copied into the new folder, so the
experiment reuses them instead of pre-training again (delete the copy to
pre-train anew).  A real folder called ``latest`` (made by older versions)
is renamed ``latest-<time>`` first.
"""

import datetime
import os
import shutil

LATEST = 'latest'
CACHED = ('pretrained.npz', 'pretrain.json')


def _stamp(now):
    return now.strftime('%Y%m%d-%H%M%S')


def new_run_dir(base='runs', now=None):
    """Create and return a new run folder under ``base``; point ``base/latest`` at it."""
    now = now or datetime.datetime.now(datetime.timezone.utc)
    os.makedirs(base, exist_ok=True)
    name = _stamp(now)
    path = os.path.join(base, name)
    k = 1
    while os.path.lexists(path):
        k += 1
        name = f'{_stamp(now)}-{k}'
        path = os.path.join(base, name)
    os.makedirs(path)
    latest = os.path.join(base, LATEST)
    if os.path.isdir(latest) and not os.path.islink(latest):
        os.rename(latest, os.path.join(base, f'{LATEST}-{_stamp(now)}'))
    elif os.path.isdir(latest):
        for cached in CACHED:
            previous = os.path.join(latest, cached)
            if os.path.isfile(previous):
                shutil.copy2(previous, os.path.join(path, cached))
    # relative link, replaced atomically (a reader never sees no 'latest')
    tmp = os.path.join(base, f'.{LATEST}.{os.getpid()}')
    if os.path.lexists(tmp):
        os.remove(tmp)
    os.symlink(name, tmp)
    os.replace(tmp, latest)
    return path
