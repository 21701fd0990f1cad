"""
A1: the pre-trained deep network, frozen.

A :class:`dlc_ros.core.controller.DeepJacobianController` whose update laws
are switched off (``learning_enabled = False``): the control law (eq16 /
eq16a) uses the Jacobian the network learned offline (Section 4 pre-training
near home) and nothing more.  The observers (eq1) still run, so its
diagnostics are comparable.  Outside the pre-training region the estimate
is not corrected, which is what the learning controller is compared with.
"""

from dlc_ros.core.controller import DeepJacobianController


def frozen_network_controller(config=None, weights_file=None, num_joints=3, task_dim=3):
    """
    Return a DeepJacobianController with frozen weights.

    ``weights_file``: pre-trained weights (dlc_ros.core.weights_io format);
    None keeps the random initialisation of ``config.init_seed``.
    """
    ctrl = DeepJacobianController(config, num_joints=num_joints, task_dim=task_dim)
    if weights_file:
        ctrl.load(weights_file)
    ctrl.learning_enabled = False
    ctrl.name = 'A1_frozen_network'
    return ctrl
