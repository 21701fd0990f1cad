"""
The core on a realistic plant: the UR5e position Jacobian (joints 1-3).

Wrists are fixed at HOME_Q; the network is pre-trained on data within
+-0.2 rad of home, then tracks a 5 cm lemniscate about 0.3 rad away from
home (outside the data) with the tracking variant.  Found while writing
this test: with the paper's leakage beta = 1 and eta_mode per_step, online
learning slowly shrinks the pre-trained weights and tracking degrades (about
1.5 -> 15 mm RMS over three 8 s laps); without leakage it improves about 3x
over the frozen network.  This test pins the leakage-free behaviour.
"""

import numpy as np
import pytest

import core_support as cs
from dlc_ros.core.config import ControllerConfig
from dlc_ros.core.controller import DeepJacobianController
from dlc_ros.core.dataset import make_dataset
from dlc_ros.core.pretrain import pretrain
from dlc_ros.robots import ur5e

pytestmark = pytest.mark.slow
HOME = ur5e.HOME_Q[:3]


def _jacobian(q3):
    return ur5e.position_jacobian(np.concatenate([q3, ur5e.HOME_Q[3:]]))[:, :3]


def test_pretrained_network_learns_online_outside_its_data():
    rng = np.random.default_rng(3)
    q = HOME + rng.uniform(-0.2, 0.2, (400, 3))
    qdot = rng.normal(0.0, 0.2, (400, 3))
    data = make_dataset(q, qdot, np.array([_jacobian(a) @ b for a, b in zip(q, qdot)]))
    cfg = ControllerConfig.tracking(beta_module_input=0.0, beta_module_output=0.0,
                                    beta_tracking_input=0.0, beta_tracking_output=0.0)
    ctrl = DeepJacobianController(cfg)
    pretrain(ctrl.network, data, epochs=300, batch_size=100, seed=0)
    weights = ctrl.network.get_weights()
    q0 = HOME + np.array([0.35, 0.25, -0.3])
    runs = {}
    for learn in (True, False):
        ctrl.network.set_weights(weights)
        ctrl.learning_enabled = learn
        runs[learn] = cs.closed_loop(ctrl, _jacobian, laps=3, period=8.0, q0=q0)
        print(f'UR5e learn={learn}: rms/lap {np.round(np.array(runs[learn]["rms"]) * 1e3, 3)}'
              f' mm')
    assert runs[True]['statuses'] == {'OK'}
    assert runs[True]['rms'][-1] < 0.5 * runs[False]['rms'][-1]
    assert runs[True]['rms'][-1] < 1e-3
