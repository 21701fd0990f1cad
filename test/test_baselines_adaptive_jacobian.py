"""A2 adaptive Jacobian control (Cheah et al. 2006): convergence and the Lyapunov sign."""

from baselines_support import Recorder, ur5e_jacobian, WRISTS
from core_support import closed_loop
import numpy as np
import pytest

from dlc_ros.core.baselines.adaptive_jacobian import AdaptiveJacobianController
from dlc_ros.core.baselines.dh_regressor import length_parameters
from dlc_ros.core.config import ControllerConfig
from dlc_ros.robots import ur5e

GAIN = 1000.0


def true_parameters():
    """Return the UR5e's published lengths (a2, a3, d4, d5, d6), m."""
    return length_parameters(ur5e.D, ur5e.A)[3]


def wrong_lengths(seed=0, error=0.3):
    """Return the published lengths each off by +-30 % (seeded signs)."""
    rng = np.random.default_rng(seed)
    return true_parameters() * (1.0 + error * rng.choice([-1.0, 1.0], 5))


class FlippedSign(AdaptiveJacobianController):
    """The same controller with the adaptation sign reversed (must fail)."""

    def learn(self, s):
        new = super().learn(s)[0]
        return [2.0 * self.theta - new]


def lyapunov(out, thetas):
    """Return V_k = |dx_k|^2 / 2 + |theta - theta_hat_k|^2 / (2 L) along a run."""
    dtheta = true_parameters() - np.array(thetas)
    return 0.5 * np.sum(out['dx'] ** 2, axis=1) + 0.5 * np.sum(dtheta ** 2, axis=1) / GAIN


def run(cls, learning=True, laps=4, normalisation=10.0):
    ctrl = cls(ControllerConfig.tracking(), dh_table=ur5e.TABLE, fixed_angles=WRISTS,
               initial_theta=wrong_lengths(), adaptation_gain=GAIN, normalisation=normalisation)
    ctrl.learning_enabled = learning
    rec = Recorder(ctrl, 'theta')
    return closed_loop(rec, ur5e_jacobian, laps=laps, period=4.0), rec.history, ctrl


def test_adaptation_removes_the_error_of_wrong_link_lengths():
    out, _, ctrl = run(AdaptiveJacobianController, laps=3)
    frozen, _, _ = run(AdaptiveJacobianController, learning=False, laps=1)
    assert out['rms'][-1] < 0.15e-3
    assert out['rms'][-1] < 0.1 * frozen['rms'][-1]
    assert out['rms'][-1] < 0.3 * out['rms'][0]
    assert out['statuses'] <= {'OK', 'WARN'}
    assert set(ctrl.theta_dict()) == {'a2', 'a3', 'd4', 'd5', 'd6'}


def test_lyapunov_function_does_not_increase_and_flipped_sign_makes_it_grow():
    # V with the constant L is the Lyapunov function of the plain law (normalisation 0);
    # the normalised step scales L by 1/m(t) in (0, 1], which V does not follow exactly.
    out, thetas, _ = run(AdaptiveJacobianController, laps=1, normalisation=0.0)
    V = lyapunov(out, thetas)
    # dV/dt = -k_p |dx|^2 in continuous time; explicit Euler adds O(dt^2)
    # per step, visible only while dx is still ~0 at the start.
    rises = np.diff(V)
    assert np.sum(rises[rises > 0.0]) < 1e-3 * V[0]
    assert V[-1] < 0.5 * V[0]
    bad, bad_thetas, _ = run(FlippedSign, laps=1, normalisation=0.0)
    bad_rises = np.diff(lyapunov(bad, bad_thetas))
    assert np.sum(bad_rises[bad_rises > 0.0]) > 100.0 * V[0]
    assert bad['rms'][-1] > out['rms'][-1]


def test_gain_must_be_positive():
    with pytest.raises(ValueError, match='adaptation_gain'):
        AdaptiveJacobianController(dh_table=ur5e.TABLE, fixed_angles=WRISTS,
                                   adaptation_gain=-1.0)


def test_normalised_step_bounds_the_change_of_the_predicted_velocity():
    # |Y dtheta| <= g |Y|_F^2 |dx| / (1 + kappa g |Y|_F^2) < |dx| / kappa for any step size
    # g = dt L (a 60 Hz pose: dt = 1/60 s); kappa = 0 is the plain step, 10x larger here.
    from dlc_ros.core.baselines.dh_regressor import regressor_from_basis
    q, qdot = np.array([0.1, -1.2, 1.1]), np.array([0.3, -0.2, 0.4])
    dx = np.array([2e-3, -1e-3, 1.5e-3])
    change = {}
    for kappa in (10.0, 0.0):
        ctrl = AdaptiveJacobianController(ControllerConfig.tracking(), dh_table=ur5e.TABLE,
                                          fixed_angles=WRISTS, initial_theta=wrong_lengths(),
                                          adaptation_gain=GAIN, normalisation=kappa)
        theta0 = ctrl.theta.copy()
        x = np.zeros(3)
        ctrl.step(q, qdot, x, x - dx, np.zeros(3), 1.0 / 60.0, 0.0)
        Y = regressor_from_basis(ctrl.regressor.basis(q), qdot)
        change[kappa] = np.linalg.norm(Y @ (ctrl.theta - theta0))
    assert 0.0 < change[10.0] < np.linalg.norm(dx) / 10.0
    assert change[0.0] > 10.0 * change[10.0]
    with pytest.raises(ValueError, match='normalisation'):
        AdaptiveJacobianController(dh_table=ur5e.TABLE, fixed_angles=WRISTS, normalisation=-1.0)
