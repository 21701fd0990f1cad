"""
The controllers the benchmark compares, built from one shared prior.

Every learning controller starts from knowledge of the home region only:

- deep_region / deep_tracking (the paper's method, eq16 / eq16a), A1 frozen
  and A5 tracking-only: the same pre-trained weights (bench.pretrained);
- A3 single layer: its output weights fitted by least squares to the same
  dataset near home;
- A4 Broyden / RLS: the true Jacobian at the start configuration (home), as
  if identified there by small exploratory motions;
- A2 adaptive Jacobian: the UR5e structure with every link length 30 % off
  (seeded signs) -- the structure is known, the lengths are not;
- A0 known Jacobian: the simulator's ground truth at every step (ceiling).

All use the experiment's tracking settings (config/tracking.yaml with
config/experiment_tracking.yaml on top, read by tools.experiment_config, the
loader of ``experiment``) except deep_region, which uses the experiment's
region settings; :func:`configs` returns both, so the benchmark prints the
gains it ran with.
"""

import numpy as np

from dlc_ros.bench.pretrained import DEFAULTS, home_dataset, pretrained_weights
from dlc_ros.core.baselines import make_baseline
from dlc_ros.core.baselines.dh_regressor import length_parameters
from dlc_ros.core.controller import DeepJacobianController
from dlc_ros.robots import ur5e as kin
from dlc_ros.tools import experiment_config

#: Table order.
NAMES = ('deep_region', 'deep_tracking', 'A0_known_jacobian', 'A1_frozen_network',
         'A2_adaptive_jacobian', 'A3_single_layer', 'A4_broyden', 'A4_rls',
         'A5_tracking_only')

#: Relative error of A2's initial link lengths.
LENGTH_ERROR = 0.3


def wrong_lengths(table=kin.TABLE, seed=0, error=LENGTH_ERROR):
    """Return the DH table's lengths each off by +-error (seeded signs)."""
    theta = length_parameters(table.d, table.a)[3]
    rng = np.random.default_rng(seed)
    return theta * (1.0 + error * rng.choice([-1.0, 1.0], theta.size))


#: Controllers built on the deep network (``deep_overrides`` apply to them).
DEEP = ('deep_region', 'deep_tracking', 'A1_frozen_network', 'A5_tracking_only')


def configs(deep_overrides=None):
    """Return (region, tracking) ControllerConfigs: the experiment's, with ``deep_overrides``."""
    region = experiment_config.controller_config('region')
    tracking = experiment_config.controller_config('tracking')
    if deep_overrides:
        region = region.replace(**deep_overrides)
        tracking = tracking.replace(**deep_overrides)
    return region, tracking


def build(name, true_jacobian, start_q=kin.HOME_Q, log=print, deep_overrides=None, seed=0):
    """
    Return controller ``name`` (one of NAMES) for the major joints.

    true_jacobian() -> (3, 3): the plant's true Jacobian now (only A0 uses
    it); start_q (6,): the start configuration (A4's initial estimate);
    deep_overrides: ControllerConfig settings changed for the DEEP ones
    (e.g. a sensitivity study of eta or beta); seed: the prior's seed (the
    pre-training samples and training order of DEEP and A3, A2's length
    error signs); 0 is the default prior.
    """
    region, tracking = configs(deep_overrides if name in DEEP else None)
    if name in DEEP:
        weights = pretrained_weights(tracking, log=log, seed=seed)
    if name == 'deep_region':
        ctrl = DeepJacobianController(region)
        ctrl.load(weights)
    elif name == 'deep_tracking':
        ctrl = DeepJacobianController(tracking)
        ctrl.load(weights)
    elif name == 'A0_known_jacobian':
        ctrl = make_baseline('known_jacobian', tracking,
                             jacobian_fn=lambda q: true_jacobian())
    elif name == 'A1_frozen_network':
        ctrl = make_baseline('frozen_network', tracking, weights_file=weights)
    elif name == 'A2_adaptive_jacobian':
        ctrl = make_baseline('adaptive_jacobian', tracking, dh_table=kin.TABLE,
                             fixed_angles=start_q[3:], initial_theta=wrong_lengths(seed=seed))
    elif name == 'A3_single_layer':
        ctrl = make_baseline('single_layer', tracking)
        ds = home_dataset(DEFAULTS['samples'], DEFAULTS['spread'], DEFAULTS['qdot_std'],
                          seed)
        ctrl.fit(ds.q, ds.qdot, ds.xdot)
    elif name in ('A4_broyden', 'A4_rls'):
        J0 = kin.position_jacobian(start_q)[:, :3]
        ctrl = make_baseline(name[3:], tracking, initial_jacobian=J0)
    elif name == 'A5_tracking_only':
        ctrl = make_baseline('tracking_only', tracking, weights_file=weights)
    else:
        raise ValueError(f'unknown controller {name!r}; choose from {list(NAMES)}')
    return ctrl
