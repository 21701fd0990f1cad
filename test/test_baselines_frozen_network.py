"""A1 frozen pre-trained network: fails where it was not trained, learning does not."""

from core_support import closed_loop, perturbed_weights, teacher_network
import numpy as np

from dlc_ros.core.baselines import make_baseline
from dlc_ros.core.config import ControllerConfig
from dlc_ros.core.controller import DeepJacobianController


def test_frozen_network_is_worse_than_the_learning_one_and_keeps_its_weights(tmp_path):
    # The perturbed teacher stands for a network trained elsewhere: its
    # Jacobian is wrong on this trajectory, which only learning can fix.
    teacher = teacher_network()
    start = DeepJacobianController(ControllerConfig.tracking())
    start.network.set_weights(perturbed_weights(teacher, 0.3))
    path = start.save(tmp_path / 'pretrained.npz')

    frozen = make_baseline('frozen_network', ControllerConfig.tracking(), weights_file=path)
    before = frozen.network.get_weights()
    bad = closed_loop(frozen, teacher.jacobian, laps=2, period=8.0)
    for name, w in frozen.network.get_weights().items():
        np.testing.assert_array_equal(w, before[name])

    learning = DeepJacobianController(ControllerConfig.tracking())
    learning.load(path)
    good = closed_loop(learning, teacher.jacobian, laps=3, period=8.0)
    assert frozen.learning_enabled is False
    assert bad['rms'][-1] > 2.0 * good['rms'][-1]
    # Frozen: no improvement from lap to lap.
    assert bad['rms'][-1] > 0.9 * bad['rms'][0]
