"""
DeepJacobianController: one control + learning step of Sections 2 and 4.

Per call of :meth:`DeepJacobianController.step` (all from the same,
pre-update weights):

1. input gate: shapes, finiteness, dt > 0; a latched fault short-circuits;
2. forward pass of every column network at q -> J_hat (eq0000), weight norms
   checked against ``weight_norm_limit`` (divergence guard);
3. control law eq16 / eq16a with the damped pseudo-inverse (safety.py),
   command finiteness and ``command_norm_limit`` check, whole-vector
   velocity scaling to ``max_joint_velocity``;
4. observers eq1 / eq1a advanced to the new measurement x (observers.py);
5. update laws eq9, eq10, eq25, eq261 (or the a-variants) integrated over
   the learning time dt_l g, dt_l = min(dt, max_step_dt) and g = eta /
   control_period (eta_mode per_step) or eta (per_second), by the
   ``weight_step``: bounded (update_laws.bounded_step, eqB1-eqB3) or
   explicit Euler, W += dt_l g alpha f(W);
   a non-finite or over-limit result is rejected and the old weights kept.

Nothing is committed on ERROR: weights and observers stay as they were and
qdot is zero.  Divergence faults (weights, command) latch until
:meth:`clear_fault`, :meth:`reset_learning` or :meth:`load`; bad input does
not latch.  k_pl = k_p (Section 4) both follow the ramp clock t.
"""

import dataclasses
import math

import numpy as np

from dlc_ros.core.config import ControllerConfig
from dlc_ros.core.control_law import control_command
from dlc_ros.core.error_functions import (kp_ramp, region_terms_of_floats, sign,
                                          tracking_potential)
from dlc_ros.core.network import ColumnNetworks
from dlc_ros.core.observers import observer_step
from dlc_ros.core.safety import (condition_number, damped_pinv, input_problem,
                                 scale_to_velocity_limit, step_inputs)
from dlc_ros.core.update_laws import bounded_step, euler_step
from dlc_ros.core.weights_io import load_weights, save_weights

OK, WARN, ERROR = 'OK', 'WARN', 'ERROR'
_STRUCTURAL = ('hidden_sizes', 'activation', 'init_seed', 'init_scale')


@dataclasses.dataclass
class StepResult:
    """
    Outcome of one step; diagnostic arrays are NaN where not computed (ERROR).

    qdot (m,) command (zeros unless ok); jacobian (p, m); tracking_error (p,)
    x - x_d; estimated_errors (n-2, p) x - x_hat_l; potentials (n-1,)
    [P(dx_hat_1)..P(dx_hat_{n-2}), P(dx)]; weight_norms in layer order
    W1..Wn, Wo1..Wo(n-2); cond = cond(J_hat).
    """

    qdot: np.ndarray
    ok: bool
    status: str
    reason: str
    jacobian: np.ndarray
    tracking_error: np.ndarray
    estimated_errors: np.ndarray
    kp: float
    potentials: np.ndarray
    cond: float
    damped: bool
    velocity_scaled: bool
    weight_norms: np.ndarray
    learning_applied: bool = False

    def learning_state(self):
        """Return the values of DeepJacobianController.learning_state_labels()."""
        return np.concatenate([
            self.weight_norms, [self.kp], self.potentials,
            [self.cond, float(self.damped), float(self.velocity_scaled),
             float(self.learning_applied)]])


class DeepJacobianController:
    """The paper's modular deep-Jacobian learning controller (numpy only)."""

    def __init__(self, config=None, num_joints=3, task_dim=3):
        """Create the networks (random, seeded by config.init_seed) and observers."""
        self.config = (config or ControllerConfig()).validate()
        self.num_joints = int(num_joints)
        self.task_dim = int(task_dim)
        self._make_network()
        self.learning_enabled = self.config.learning_enabled
        self.x_hat = np.zeros((self.network.num_modules, self.task_dim))
        self._observers_ready = False
        self.fault = ''

    def _make_network(self):
        c = self.config
        self.network = ColumnNetworks(self.num_joints, self.task_dim, c.hidden_sizes,
                                      c.activation, c.init_seed, c.init_scale)

    # ----------------------------------------------------------------- state
    def reset(self, x):
        """
        Set every observer to x (eq1 initial condition x_hat_l(0) = x(0)); return True.

        Call it when a trajectory starts or after a gap in the inputs.  A
        non-finite or wrong-sized x is not applied: the observers are instead
        reset to the x of the next valid step, and False is returned.
        """
        x = np.asarray(x, dtype=float).ravel()
        if x.shape != (self.task_dim,) or not np.all(np.isfinite(x)):
            self._observers_ready = False
            return False
        self.x_hat[:] = x
        self._observers_ready = True
        return True

    def reset_learning(self):
        """Re-create the random initial weights and clear a latched fault."""
        self._make_network()
        self.fault = ''

    def clear_fault(self):
        """Clear a latched divergence fault (weights are kept)."""
        self.fault = ''

    def set_config(self, config):
        """
        Switch to a new validated config; structural settings must not change.

        Raises ConfigError naming the structural setting otherwise.
        """
        from dlc_ros.core.config import ConfigError
        config.validate()
        for name in _STRUCTURAL:
            if getattr(config, name) != getattr(self.config, name):
                raise ConfigError(f'{name} is read-only at run time '
                                  f'({getattr(self.config, name)!r} -> '
                                  f'{getattr(config, name)!r})')
        self.config = config

    def jacobian(self, q):
        """Return the current estimate J_hat(q) (p, m)."""
        return self.network.jacobian(np.asarray(q, dtype=float))

    def save(self, path, metadata=None):
        """Write the weights file (see weights_io); return the path."""
        meta = {'variant': self.config.variant}
        meta.update(metadata or {})
        return save_weights(path, self.network, meta)

    def load(self, path):
        """Load a weights file (refused with WeightsFileError if it does not fit)."""
        meta = load_weights(path, self.network)
        self.fault = ''
        return meta

    def learning_state_labels(self):
        """Return the labels of StepResult.learning_state(), in order."""
        L = self.network.num_modules
        return ([f'weight_norm/{name}' for name in self.network.layer_names()] + ['kp']
                + [f'potential/l{i + 1}' for i in range(L)] + ['potential/tracking']
                + ['cond', 'damped', 'velocity_scaled', 'learning_applied'])

    # ------------------------------------------------------------------ step
    def _error(self, reason, norms=None, kp=math.nan, latch=False):
        if latch:
            self.fault = reason
        m, p, L = self.num_joints, self.task_dim, self.network.num_modules
        if norms is None:
            norms = self.network.weight_norms()
        nan = np.full
        return StepResult(np.zeros(m), False, ERROR, reason, nan((p, m), np.nan),
                          nan(p, np.nan), nan((L, p), np.nan), kp, nan(L + 1, np.nan),
                          math.nan, False, False, norms)

    def step(self, q, qdot, x, x_d, xdot_d, dt, t):
        """
        Run one control + learning step; return a StepResult.

        q, qdot (m,) rad, rad/s (measured); x, x_d (p,) m; xdot_d (p,) m/s;
        dt (s) since the previous step (> 0); t (s) since the current
        trajectory started (k_p ramp clock).  Observers are reset to x on
        the first call if :meth:`reset` was not called.
        """
        c, net = self.config, self.network
        m, p = self.num_joints, self.task_dim
        try:
            q, qdot, x, x_d, xdot_d, dt, t = step_inputs(m, p, q, qdot, x, x_d, xdot_d, dt, t)
        except (TypeError, ValueError) as exc:
            return self._error(f'bad input shape or type: {exc}')
        if self.fault:
            return self._error(f'latched fault: {self.fault}')
        problem = input_problem(q, qdot, x, x_d, xdot_d, dt, t)
        if problem:
            return self._error(problem)
        norm_list = _norms(net.arrays())
        norms = np.array(norm_list)
        bad = _over_limit(norm_list, c.weight_norm_limit, net._names)
        if bad:
            return self._error(bad, norms, latch=True)
        if not self._observers_ready:
            self.reset(x)

        # Control (eq16 / eq16a) from the current weights.
        cache = net.forward(q)
        J = cache.jacobian
        kp = kp_ramp(t - c.kp_ramp_start_time, c.kp_initial, c.kp_final, c.kp_ramp_duration)
        dx = x - x_d
        if c.variant == 'tracking':
            E, S, P_track = dx, sign(dx), tracking_potential(dx)
        else:
            E, P_track, S = region_terms_of_floats(dx.tolist(), c.region_bound,
                                                   c.region_exponent, c.sat_width)
            E, S = np.array(E), np.array(S)
        J_pinv, sv, damped = damped_pinv(J, c.damping_sigma_threshold, c.damping_max)
        qdot_cmd = control_command(J, J_pinv, xdot_d, E, S, kp, c.ks)
        cmd_norm = math.sqrt(float(np.dot(qdot_cmd, qdot_cmd)))
        if not math.isfinite(cmd_norm):
            return self._error('non-finite joint velocity command', norms, kp, latch=True)
        if cmd_norm > c.command_norm_limit:
            return self._error(f'command norm {cmd_norm:.4g} rad/s exceeds '
                               f'command_norm_limit = {c.command_norm_limit}',
                               norms, kp, latch=True)
        qdot_cmd, scaled = scale_to_velocity_limit(qdot_cmd, c.max_joint_velocity)

        # Observers (eq1 / eq1a) with the measured qdot.
        net_vel = net.module_velocities(cache, qdot)
        x_hat_new, e_hat = observer_step(self.x_hat, x, net_vel, dt, kp, c.ksl, c.variant,
                                         c.observer_bound, c.observer_sat_width,
                                         c.region_exponent)
        if c.variant == 'tracking':
            E_hat = e_hat
            pots = np.empty(len(e_hat) + 1)
            pots[:-1] = tracking_potential(e_hat)
            pots[-1] = P_track
        else:
            rows = [region_terms_of_floats(row, c.observer_bound, c.region_exponent)
                    for row in e_hat.tolist()]
            E_hat = np.array([r[0] for r in rows]).reshape(e_hat.shape)
            pots = np.array([r[1] for r in rows] + [P_track])

        # Update laws (eq9-eq261 or eq9a-eq261a), bounded or Euler step.
        reasons = []
        dt_learn = dt
        if dt > c.max_step_dt:
            dt_learn = c.max_step_dt
            reasons.append(f'dt = {dt:.4g} s clamped to max_step_dt = {c.max_step_dt}')
        learned = False
        if self.learning_enabled:
            bad = self._apply_updates(cache, qdot, E_hat, E, dt_learn, norms)
            if bad:
                return self._error(bad, norms, kp, latch=True)
            learned = True
        self.x_hat = x_hat_new

        if damped:
            reasons.append(f'near singularity (sigma_min {sv[-1]:.3g} m/rad): damped')
        if scaled:
            reasons.append('joint velocity limit: command scaled')
        return StepResult(qdot_cmd, True, WARN if reasons else OK, '; '.join(reasons), J,
                          dx, e_hat, kp, pots, condition_number(sv), damped, scaled, norms,
                          learned)

    def _apply_updates(self, cache, qdot, E_hat, E, dt, old_norms):
        """Integrate the update laws one step; return a reason if rejected."""
        c, net = self.config, self.network
        gain = dt * c.eta / (c.control_period if c.eta_mode == 'per_step' else 1.0)
        old_norms = old_norms.tolist()
        step = bounded_step if c.weight_step == 'bounded' else euler_step    # weight_step
        new = step(net, cache, qdot, E_hat, E, c, gain, c.estimated_error_learning, old_norms)
        norms = [v if w is w_old else math.sqrt(np.vdot(w, w))
                 for w, w_old, v in zip(new, net.arrays(), old_norms)]
        if not all(map(math.isfinite, norms)):
            return 'weight update produced non-finite values (rejected, weights kept)'
        bad = _over_limit(norms, c.weight_norm_limit, net._names)
        if bad:
            return bad + ' after update (rejected, weights kept)'
        n = net.num_layers
        net.W, net.Wo = new[:n], new[n:]
        return ''


def _norms(arrays):
    """Return the Frobenius norm of each array as a list of floats."""
    return [math.sqrt(np.vdot(a, a)) for a in arrays]


def _over_limit(norms, limit, names):
    """Return a reason naming the first layer whose norm is non-finite or > limit."""
    for name, v in zip(names, norms):
        if not v <= limit:
            return f'weight norm of {name} = {v:.4g} exceeds weight_norm_limit = {limit}'
    return ''
