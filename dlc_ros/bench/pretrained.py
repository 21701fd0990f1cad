"""
Pre-trained starting points of the learning controllers (cached, seeded).

Section 4 of Matsuno & Cheah: the network is pre-trained offline on
(q, qdot, xdot) samples collected only in a region around home.  Here the
samples come from the robot description's DH kinematics (``robot``, default
the UR5e; identical to the MJCF) in a box of +-``spread`` rad around the
home angles of its controlled joints (UR5e: the three major ones), the
others at home.  The deep weights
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
from dlc_ros import robots

#: Settings of the benchmark's pre-training (all enter the cache key).
DEFAULTS = dict(samples=2000, spread=0.2, qdot_std=0.3, seed=0, epochs=300,
                learning_rate=3e-3, batch_size=100)


def cache_dir():
    """Return (and create) the benchmark cache directory."""
    base = os.environ.get('XDG_CACHE_HOME') or tempfile.gettempdir()
    path = os.path.join(base, 'dlc_ros', 'bench')
    os.makedirs(path, exist_ok=True)
    return path


def home_dataset(samples, spread, qdot_std, seed, robot=robots.DEFAULT_ROBOT):
    """Return a Dataset of exact samples near home (controlled joints, the others at home)."""
    arm = robots.get(robot)
    idx = arm.controlled_indices()
    rng = np.random.default_rng(seed)
    q = arm.home[idx] + rng.uniform(-spread, spread, (samples, len(idx)))
    qdot = rng.normal(0.0, qdot_std, (samples, len(idx)))
    full = np.array(arm.home, dtype=float)
    xdot = np.empty((samples, 3))
    for k, (a, b) in enumerate(zip(q, qdot)):
        full[idx] = a
        xdot[k] = arm.position_jacobian(full)[:, idx] @ b
    return make_dataset(q, qdot, xdot)


def pretrained_weights(config, log=print, robot=robots.DEFAULT_ROBOT, **overrides):
    """
    Return the path of pre-trained weights for ``config``'s network shape.

    Trains once per distinct setting (a few seconds) and caches the file.
    """
    s = dict(DEFAULTS, **overrides)
    key = dict(s, hidden_sizes=list(config.hidden_sizes), activation=config.activation,
               init_seed=config.init_seed, init_scale=config.init_scale)
    if robot != robots.DEFAULT_ROBOT:  # the UR5e's key (and cache files) as before
        key['robot'] = robot
    digest = hashlib.sha1(json.dumps(key, sort_keys=True).encode()).hexdigest()[:12]
    path = os.path.join(cache_dir(), f'pretrained_{digest}.npz')
    if os.path.exists(path):
        return path
    ds = home_dataset(s['samples'], s['spread'], s['qdot_std'], s['seed'], robot)
    ctrl = DeepJacobianController(config, ds.q.shape[1])
    log(f'pre-training {config.hidden_sizes} on {len(ds.q)} samples near home '
        f'(+-{s["spread"]} rad), {s["epochs"]} epochs ...')
    res = pretrain(ctrl.network, ds, epochs=s['epochs'], learning_rate=s['learning_rate'],
                   batch_size=s['batch_size'], seed=s['seed'])
    log(f'  loss {res.initial_loss:.3g} -> {res.final_loss:.3g} (m/s)^2; cached {path}')
    ctrl.save(path, {'pretrain': key, 'final_loss': res.final_loss})
    return path
