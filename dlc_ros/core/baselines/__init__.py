"""
Baseline controllers (issue 8), same interface as DeepJacobianController.

========================  ===================================================
name                      controller
========================  ===================================================
``known_jacobian``        A0 resolved rate with the true Jacobian (ceiling)
``frozen_network``        A1 pre-trained deep network, weights frozen
``adaptive_jacobian``     A2 Cheah et al. 2006 adaptive Jacobian (DH lengths)
``single_layer``          A3 single-layer network per column, Lyapunov update
``broyden`` / ``rls``     A4 Jacobian from measured increments
``tracking_only``         A5 deep network, all layers from the tracking error
========================  ===================================================

:func:`make_baseline` builds one by name (for the controller node's
``controller_type`` style parameter and the benchmark).
"""

from dlc_ros.core.baselines.adaptive_jacobian import AdaptiveJacobianController
from dlc_ros.core.baselines.frozen_network import frozen_network_controller
from dlc_ros.core.baselines.known_jacobian import KnownJacobianController
from dlc_ros.core.baselines.secant_estimation import SecantJacobianController
from dlc_ros.core.baselines.single_layer import SingleLayerController
from dlc_ros.core.baselines.tracking_only import TrackingOnlyDeepController

#: Names accepted by :func:`make_baseline`.
BASELINES = ('known_jacobian', 'frozen_network', 'adaptive_jacobian', 'single_layer',
             'broyden', 'rls', 'tracking_only')


def make_baseline(name, config=None, num_joints=3, task_dim=3, **kwargs):
    """
    Return the baseline controller ``name`` (one of BASELINES).

    Extra keyword arguments go to its constructor: ``jacobian_fn`` (required
    by known_jacobian), ``weights_file`` (frozen_network, tracking_only),
    ``dh_table`` and ``fixed_angles`` (adaptive_jacobian, required: the
    arm's kinematic structure; ``initial_theta`` defaults to the table's
    lengths, i.e. no kinematic error), ``initial_jacobian`` (broyden, rls; required),
    and each class's gains.  Raises ValueError naming the choices.
    """
    if name == 'known_jacobian':
        return KnownJacobianController(kwargs.pop('jacobian_fn'), config, num_joints,
                                       task_dim, **kwargs)
    if name == 'frozen_network':
        return frozen_network_controller(config, kwargs.pop('weights_file', None),
                                         num_joints, task_dim)
    if name == 'adaptive_jacobian':
        return AdaptiveJacobianController(kwargs.pop('dh_table'), kwargs.pop('fixed_angles'),
                                          config, num_joints, task_dim, **kwargs)
    if name == 'single_layer':
        return SingleLayerController(config, num_joints, task_dim, **kwargs)
    if name in ('broyden', 'rls'):
        return SecantJacobianController(kwargs.pop('initial_jacobian'), config, num_joints,
                                        task_dim, method=name, **kwargs)
    if name == 'tracking_only':
        weights = kwargs.pop('weights_file', None)
        ctrl = TrackingOnlyDeepController(config, num_joints, task_dim, **kwargs)
        if weights:
            ctrl.load(weights)
        return ctrl
    raise ValueError(f'unknown baseline {name!r}; choose one of {list(BASELINES)}')
