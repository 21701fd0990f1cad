"""
The boundary layer of tracking control's robust term (eqS1, eqS2 in control_law).

On the teacher plant (core_support) at the experiment's learning gains and k_s
= 0.03 m/s: with the paper's sgn the joint velocity command chatters (the
relay flips every other step), with the layer (robust_layer_steps 8) it is
smooth and the tracking error stays sub-millimetre.  Measured when written:
sgn 0.129 rad/s RMS change per step, 55 % sign flips, 0.25 mm; layer 0.0013
rad/s, 0.2 %, 0.34 mm (the paper's k_s 0.001: 0.0027 rad/s, 2.5 mm).
"""

import numpy as np
from core_support import DT, lemniscate, perturbed_weights, Q0, teacher_network

from dlc_ros.core.config import ControllerConfig
from dlc_ros.core.controller import DeepJacobianController
from dlc_ros.report.metrics import command_stats

GAINS = {f'{g}_{n}': v for g, v in (('alpha', 4.0), ('beta', 0.1))
         for n in ('module_input', 'module_output', 'tracking_input', 'tracking_output')}


def _run(steps=3000, **changes):
    teacher = teacher_network()
    ctrl = DeepJacobianController(ControllerConfig.tracking(**GAINS, **changes))
    ctrl.network.set_weights(perturbed_weights(teacher, 0.2))
    q, qdot, x = Q0.copy(), np.zeros(3), np.zeros(3)
    ctrl.reset(x)
    cmds, errs = [], []
    for i in range(steps):
        t = i * DT
        x_d, xdot_d = lemniscate(t, 4.0)
        res = ctrl.step(q, qdot, x, x_d, xdot_d, DT, t)
        assert res.ok, res.reason
        cmds.append(res.qdot)
        errs.append(np.linalg.norm(x - x_d))
        qdot = res.qdot
        x = x + DT * (teacher.jacobian(q) @ qdot)
        q = q + DT * qdot
    settled = slice(steps // 3, None)
    return (command_stats(np.array(cmds[settled])),
            float(np.sqrt(np.mean(np.square(errs[settled])))))


def test_boundary_layer_removes_the_relay_chatter_and_keeps_the_accuracy():
    relay, relay_err = _run(ks=0.03)
    layer, layer_err = _run(ks=0.03, robust_layer_steps=8.0)
    assert relay['rms_change'] > 0.05 and relay['sign_flip_fraction'] > 0.3   # chatters
    assert layer['rms_change'] < 0.05 * relay['rms_change']
    assert layer['rms_change'] < 0.003 and layer['sign_flip_fraction'] < 0.05
    assert layer_err < 0.6e-3 and layer_err < 2.0 * relay_err
