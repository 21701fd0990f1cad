"""
A1: the pre-trained deep network, frozen.

A :class:`dlc_ros.core.controller.DeepJacobianController` whose update laws
never run: the control law (eq16 / eq16a) uses the Jacobian the network
learned offline (Section 4 pre-training near home) and nothing more.  The
observers (eq1) still run, so its diagnostics are comparable.  Outside the
pre-training region the estimate is not corrected, which is what the
learning controller is compared with.
"""

from dlc_ros.core import registry
from dlc_ros.core.controller import DeepJacobianController
from dlc_ros.core.pipeline import REINITIALISE, WEIGHTS_FILE


@registry.register('frozen_network', 'the deep network of weights_file, never learning',
                   label='A1_frozen_network', order=20)
class FrozenNetworkController(DeepJacobianController):
    """DeepJacobianController without learning (no LEARNING capability)."""

    name = 'A1_frozen_network'
    capabilities = frozenset({WEIGHTS_FILE, REINITIALISE})

    def __init__(self, config=None, num_joints=3, task_dim=3, weights_file=None):
        """Create the network and load ``weights_file`` (None: seeded random weights)."""
        super().__init__(config, num_joints, task_dim, weights_file)
        self.learning_enabled = False

    def learn(self, s):
        """Never change the weights."""
        return None
