"""
Pre-trained starting points of the learning controllers (cached, seeded).

Section 4 of Matsuno & Cheah: the network is pre-trained offline on
(q, qdot, xdot) samples collected only in a region around home.  Here the
samples come from the UR5e's DH kinematics (dlc_ros.robots.ur5e,
identical to the MJCF to 1e-6 m) in a box of +-``spread`` rad around the
home angles of the three major joints, wrists at home.  The deep weights
are fitted with :func:`dlc_ros.core.pretrain.pretrain` and cached as a
weights file under the user cache directory (``$XDG_CACHE_HOME/dlc_ros`` or
the temp dir), keyed by every setting, so repeated benchmark runs reuse them.
"""

import hashlib
import json
import os
import tempfile

import numpy as np

from dlc_ros.core.controller import DeepJacobianController
from dlc_ros.core.dataset import make_dataset
from dlc_ros.core.pretrain import pretrain
from dlc_ros.robots import ur5e as kin

#: Settings of the benchmark's pre-training (all enter the cache key).
DEFAULTS = dict(samples=2000, spread=0.2, qdot_std=0.3, seed=0, epochs=300,
                learning_rate=3e-3, batch_size=100)


def cache_dir():
    """Return (and create) the benchmark cache directory."""
    base = os.environ.get('XDG_CACHE_HOME') or tempfile.gettempdir()
    path = os.path.join(base, 'dlc_ros', 'bench')
    os.makedirs(path, exist_ok=True)
    return path


def home_dataset(samples, spread, qdot_std, seed):
    """Return a Dataset of exact UR5e samples near home (major joints, wrists fixed)."""
    rng = np.random.default_rng(seed)
    home = kin.HOME_Q[:3]
    q = home + rng.uniform(-spread, spread, (samples, 3))
    qdot = rng.normal(0.0, qdot_std, (samples, 3))
    wrists = kin.HOME_Q[3:]
    xdot = np.array([kin.position_jacobian(np.concatenate([a, wrists]))[:, :3] @ b
                     for a, b in zip(q, qdot)])
    return make_dataset(q, qdot, xdot)


def pretrained_weights(config, log=print, **overrides):
    """
    Return the path of pre-trained weights for ``config``'s network shape.

    Trains once per distinct setting (a few seconds) and caches the file.
    """
    s = dict(DEFAULTS, **overrides)
    key = dict(s, hidden_sizes=list(config.hidden_sizes), activation=config.activation,
               init_seed=config.init_seed, init_scale=config.init_scale)
    digest = hashlib.sha1(json.dumps(key, sort_keys=True).encode()).hexdigest()[:12]
    path = os.path.join(cache_dir(), f'pretrained_{digest}.npz')
    if os.path.exists(path):
        return path
    ds = home_dataset(s['samples'], s['spread'], s['qdot_std'], s['seed'])
    ctrl = DeepJacobianController(config)
    log(f'pre-training {config.hidden_sizes} on {len(ds.q)} samples near home '
        f'(+-{s["spread"]} rad), {s["epochs"]} epochs ...')
    res = pretrain(ctrl.network, ds, epochs=s['epochs'], learning_rate=s['learning_rate'],
                   batch_size=s['batch_size'], seed=s['seed'])
    log(f'  loss {res.initial_loss:.3g} -> {res.final_loss:.3g} (m/s)^2; cached {path}')
    ctrl.save(path, {'pretrain': key, 'final_loss': res.final_loss})
    return path
