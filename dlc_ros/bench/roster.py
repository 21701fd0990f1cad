"""
The controllers the benchmark compares, built from one shared prior.

Every learning controller starts from knowledge of the home region only:

- deep_region / deep_tracking (the paper's method, eq16 / eq16a), A1 frozen
  and A5 tracking-only: the same pre-trained weights (bench.pretrained);
- A3 single layer: its output weights fitted by least squares to the same
  dataset near home;
- A4 Broyden / RLS: the true Jacobian at the start configuration (home), as
  if identified there by small exploratory motions; they are told the pose
  sensor's noise sigma (``pose_noise_std``, a datasheet figure) to skip
  increments shorter than the noise (secant_estimation);
- A2 adaptive Jacobian: the arm's DH structure with every link length 30 %
  off (seeded signs) -- the structure is known, the lengths are not;
- A0 known Jacobian: the simulator's ground truth at every step (ceiling).

The same rules place any other registered controller (dlc_ros.core.registry)
in the table: pre-trained weights if it has weights files, the true Jacobian
at start if it needs an initial one, the ground truth if it needs that.
All use the experiment's tracking settings (config/tracking.yaml with
config/experiment_tracking.yaml on top, read by dlc_ros.experiment_config, the
loader of ``experiment``) except deep_region, which uses the experiment's
region settings; :func:`configs` returns both, so the benchmark prints the
gains it ran with.
"""

import numpy as np

from dlc_ros.bench.pretrained import DEFAULTS, home_dataset, pretrained_weights
from dlc_ros.core import registry
from dlc_ros.core.baselines.dh_regressor import length_parameters
from dlc_ros.core.controller import DeepJacobianController
from dlc_ros.core.pipeline import WEIGHTS_FILE
from dlc_ros import experiment_config, robots

#: Relative error of A2's initial link lengths.
LENGTH_ERROR = 0.3


def wrong_lengths(table=None, seed=0, error=LENGTH_ERROR):
    """Return the DH table's lengths (default the UR5e's) each off by +-error (seeded signs)."""
    table = table or robots.get().dh
    theta = length_parameters(table.d, table.a)[3]
    rng = np.random.default_rng(seed)
    return theta * (1.0 + error * rng.choice([-1.0, 1.0], theta.size))


def _labels():
    """Return {benchmark label: registered name} of every controller but ``deep``."""
    return {i.label: i.name for i in registry.controllers() if i.name != 'deep'}


#: Table order: the paper's two variants, then every registered baseline.
NAMES = ('deep_region', 'deep_tracking') + tuple(_labels())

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


def _fit_single_layer(ctrl, seed, arm):
    ds = home_dataset(DEFAULTS['samples'], DEFAULTS['spread'], DEFAULTS['qdot_std'], seed,
                      arm.name)
    ctrl.fit(ds.q, ds.qdot, ds.xdot)


#: Extra prior of a baseline beyond what its needs and capabilities give (module doc).
_KWARGS = {'A2_adaptive_jacobian':
           lambda seed, arm: {'initial_theta': wrong_lengths(arm.dh, seed=seed)}}
_PRIOR = {'A3_single_layer': _fit_single_layer}


def build(name, true_jacobian, start_q=None, log=print, deep_overrides=None, seed=0,
          prior=None, robot=robots.DEFAULT_ROBOT, pose_noise_std=0.0):
    """
    Return controller ``name`` (one of NAMES) for the robot's controlled joints.

    robot: the robot description (default the UR5e: the three major joints);
    true_jacobian() -> (3, m): the plant's true Jacobian now (given to the
    controllers that need it); start_q (n,): the start configuration
    (default home; the initial Jacobian of those that need one, the fixed
    angles of the other joints in the kinematic structure); deep_overrides:
    ControllerConfig settings changed for the DEEP ones (e.g. a sensitivity
    study of eta or beta); seed: the prior's seed (the pre-training samples
    and training order of the weights-file controllers and A3, A2's length
    error signs); 0 is the
    default prior; prior: pre-training settings of the weights-file
    controllers changed from bench.pretrained.DEFAULTS (e.g. a poor prior:
    fewer samples and epochs, bench.sweep.PRIORS); pose_noise_std (m): the
    pose sensor's noise, told to the controllers that need it
    (registry.POSE_NOISE: the A4 estimators).
    """
    arm = robots.get(robot)
    idx = arm.controlled_indices()
    start_q = arm.home if start_q is None else np.asarray(start_q, dtype=float)
    rest = [k for k in range(arm.num_joints) if k not in idx]
    pre = dict(prior or {}, seed=seed, robot=arm.name)
    if name not in NAMES:
        raise ValueError(f'unknown controller {name!r}; choose from {list(NAMES)}')
    region, tracking = configs(deep_overrides if name in DEEP else None)
    if name in ('deep_region', 'deep_tracking'):
        ctrl = DeepJacobianController(region if name == 'deep_region' else tracking, len(idx))
        ctrl.load(pretrained_weights(tracking, log=log, **pre))
        return ctrl
    info = registry.info(_labels()[name])
    kwargs = _KWARGS.get(name, lambda s, a: {})(seed, arm)
    if registry.POSE_NOISE in info.needs:
        kwargs['measurement_noise'] = float(pose_noise_std)
    if registry.TRUE_JACOBIAN in info.needs:
        kwargs['jacobian_fn'] = lambda q: true_jacobian()
    if registry.KINEMATIC_STRUCTURE in info.needs:
        kwargs.update(dh_table=arm.dh, fixed_angles=start_q[rest])
    if registry.INITIAL_JACOBIAN in info.needs:
        kwargs['initial_jacobian'] = arm.position_jacobian(start_q)[:, idx]
    ctrl = info.factory(tracking, len(idx), 3, **kwargs)
    if WEIGHTS_FILE in ctrl.capabilities:
        ctrl.load(pretrained_weights(tracking, log=log, **pre))
    _PRIOR.get(name, lambda c, s, a: None)(ctrl, seed, arm)
    return ctrl
