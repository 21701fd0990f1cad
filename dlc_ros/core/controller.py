"""
DeepJacobianController: the paper's controller (Sections 2 and 4) in the step pipeline.

The shared step (dlc_ros.core.pipeline: input gate, weight-norm guard,
damped pseudo-inverse, command guards and velocity scaling, rejection of a
bad update) runs these hooks, all from the same pre-update weights:

- estimate: forward pass of every column network at q -> J_hat (eq0000);
- command: control law eq16 / eq16a (region or tracking error terms);
- observe: observers eq1 / eq1a advanced to the new measurement x
  (observers.py), committed with the step;
- learn: update laws eq9, eq10, eq25, eq261 (or the a-variants) integrated
  over the learning time dt_l g, dt_l = min(dt, max_step_dt) and g =
  eta / control_period (eta_mode per_step) or eta (per_second), by the
  ``weight_step``: bounded (update_laws.bounded_step, eqB1-eqB3) or
  explicit Euler, W += dt_l g alpha f(W).

These hooks are the reference; with ``core_kernel`` numba (or auto with numba
installed) the same step runs compiled (dlc_ros.core.kernels.deep_step), in
this class only, not in its subclasses.

k_pl = k_p (Section 4) both follow the ramp clock t.
"""

import numpy as np

from dlc_ros.core import registry
from dlc_ros.core.config import ControllerConfig
from dlc_ros.core.control_law import control_command_rows, layer_width
from dlc_ros.core.error_functions import region_terms_of_floats, robust_sign_of_floats
from dlc_ros.core.network import network_from_config, STRUCTURAL_SETTINGS
from dlc_ros.core.observers import observer_step
from dlc_ros.core.pipeline import (ERROR, LEARNING, OK, REINITIALISE, StepPipeline,
                                   StepResult, WARN, WEIGHTS_FILE)
from dlc_ros.core.update_laws import (bounded_step, euler_step, learning_time, limit_error,
                                      sigma_floor_push)
from dlc_ros.core.weights_io import load_weights, save_weights

__all__ = ['DeepJacobianController', 'ERROR', 'OK', 'StepResult', 'WARN']


@registry.register('deep', "the paper's deep Jacobian controller (loads weights_file)",
                   label='deep', order=0)
class DeepJacobianController(StepPipeline):
    """The paper's modular deep-Jacobian learning controller (numpy, or compiled)."""

    name = 'deep'
    capabilities = frozenset({WEIGHTS_FILE, LEARNING, REINITIALISE})
    structural_settings = STRUCTURAL_SETTINGS

    def __init__(self, config=None, num_joints=3, task_dim=3, weights_file=None):
        """Create the networks (random, seeded by config.init_seed) and observers."""
        super().__init__(config, num_joints, task_dim)
        self._make_network()
        self.x_hat = np.zeros((self.network.num_modules, self.task_dim))
        self._observers_ready = False
        if weights_file:
            self.load(weights_file)
        self.select_kernel(self.config.core_kernel)

    @staticmethod
    def default_config():
        """Return the paper's region-control config."""
        return ControllerConfig()

    def _make_network(self):
        self.network = network_from_config(self.config, self.num_joints, self.task_dim)

    @property
    def num_modules(self):
        """Return n - 2, the number of estimated-error modules."""
        return self.network.num_modules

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

    def jacobian(self, q):
        """Return the current estimate J_hat(q) (p, m)."""
        return self.network.jacobian(np.asarray(q, dtype=float))

    def parameters(self):
        """Return the weight arrays W1..Wn, Wo1..Wo(n-2) (no copy)."""
        return self.network.arrays()

    def parameter_names(self):
        """Return the weight array names (network.layer_names())."""
        return self.network.layer_names()

    def set_parameters(self, arrays):
        """Replace the weights (network.arrays() layout; the arrays are kept, not copied)."""
        n = self.network.num_layers
        self.network.W, self.network.Wo = list(arrays[:n]), list(arrays[n:])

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

    # ----------------------------------------------------------------- hooks
    def estimate(self, s):
        """Forward pass at q: J_hat (eq0000); observers start at x if not reset."""
        if not self._observers_ready:
            self.reset(s.x)
        s.cache = self.network.forward(s.q)
        return s.cache.jacobian

    def command(self, s):
        r"""
        Return eq16 (region) or eq16a (tracking) from the current weights.

        Tracking: S = sgn(Delta x), or with ``robust_boundary_layer`` phi > 0
        the boundary layer sat(Delta x; phi) of eqS1, phi of eqS2 (control_law:
        why, and why the update laws and the observers keep theirs).

        ``region_error_limit`` xi_max > 0 clips each axis of the region
        error before it enters eq16 and eq25/eq261:

        .. math::

            \Delta\xi^s_i = \mathrm{clip}(\Delta\xi_i, -\xi_{max}, \xi_{max})
              = \partial P^s / \partial \Delta x_i                     \quad (eqR1)

        P^s the paper's region potential (whose gradient is eq17's
        Delta xi) with its cubic growth replaced by a linear one from
        |Delta xi_i| = xi_max on: still C^1, zero inside the bound b and
        increasing outside it, so the Lyapunov argument of Section 3 reads
        the same with Delta xi^s for Delta xi (both the control term and the
        update laws use it), and the set it converges to (|Delta x_i| <= b)
        is the same.  What changes is large errors: with N = 2,
        |Delta xi_i| ~ |Delta x_i|^3 / b^2 gives k_p J_hat^T Delta xi of
        100 rad/s at a 3 cm error (b = 1 mm), beyond command_norm_limit,
        while eqR1 bounds the term by k_p |J_hat| sqrt(p) xi_max.  The
        paper's experiment starts next to the lemniscate and never meets
        such errors; this package's approach moves do.
        """
        c, dx = self.config, s.dx.tolist()
        if c.variant == 'tracking':
            E, S = dx, robust_sign_of_floats(dx, layer_width(c, s.dt))    # sgn / eqS1
            s.p_track = 0.5 * sum([v * v for v in dx])
            s.E = s.dx
        else:
            E, s.p_track, S = region_terms_of_floats(dx, c.region_bound, c.region_exponent,
                                                     c.sat_width)
            lim = c.region_error_limit
            if lim > 0.0:                                                # eqR1
                E = [min(max(v, -lim), lim) for v in E]
            s.E = np.array(E)
        return control_command_rows(s.J_rows, s.pinv_rows, s.xdot_d.tolist(), E, S, s.kp,
                                    c.ks)

    def observe(self, s):
        """Advance the observers (eq1 / eq1a) with the measured qdot; not yet committed."""
        c = self.config
        net_vel = self.network.module_velocities(s.cache, s.qdot)
        s.x_hat_new, e_hat = observer_step(self.x_hat, s.x, net_vel, s.dt, s.kp, c.ksl,
                                           c.variant, c.observer_bound,
                                           c.observer_sat_width, c.region_exponent)
        s.e_hat = e_hat
        if c.variant == 'tracking':
            s.E_hat = e_hat
            pots = [0.5 * sum([v * v for v in row]) for row in e_hat.tolist()]
        else:
            rows = [region_terms_of_floats(row, c.observer_bound, c.region_exponent)
                    for row in e_hat.tolist()]
            s.E_hat = np.array([r[0] for r in rows]).reshape(e_hat.shape)
            pots = [r[1] for r in rows]
        pots.append(s.p_track)
        s.potentials = np.array(pots)

    def learn(self, s):
        """Return the weights after one step of the update laws (eq9-eq261 / eq9a-eq261a)."""
        c = self.config
        gain = learning_time(s.dt_learn, c)                 # eta per step, eqB6
        step = bounded_step if c.weight_step == 'bounded' else euler_step    # weight_step
        E_hat, E = s.E_hat, s.E
        if c.learning_error_limit > 0.0:                  # learning_error_limit
            E_hat, E = limit_error(E_hat, c.learning_error_limit), \
                limit_error(E, c.learning_error_limit)
        new = step(self.network, s.cache, s.qdot, E_hat, E, c, gain,
                   c.estimated_error_learning, s.norms)
        floor = c.jacobian_sigma_floor
        if floor > 0.0 and s.sv[-1] < floor:                            # eqP1
            new = self._raise_sigma_min(new, s, gain, floor)
        return new

    def _raise_sigma_min(self, new, s, gain, floor):
        r"""
        Return ``new`` plus a step of the tracking layers that raises sigma_min(J_hat(q)).

        With (u, sigma_min, v) the smallest singular triple of J_hat(q),
        sigma_min = u^T J_hat(q) v, so its gradient in the tracking-layer
        weights is the gradient term G of eq25/eq261 evaluated with the error
        u and the joint velocity v.  Below ``jacobian_sigma_floor`` sigma_f
        the weights also follow

        .. math::

            dW/ds = \alpha\, G(e = (\sigma_f - \sigma_{min}) u,\ \dot q = v)
                                                                  \qquad (eqP1)

        (no leakage; the same weight step, eqB2-eqB4, so it is bounded): a
        barrier that pushes sigma_min back up, zero above sigma_f.  Why: on a
        planar path (the circle) the update laws excite J_hat only along the
        joint velocities the path uses, and at high gains they drive its
        smallest singular value to 0 within a few laps while the true one
        stays ~0.24 m/rad; the arm then stalls (docs/gains.md section 0.7).
        """
        e, v = sigma_floor_push(s.J, floor)
        cached = getattr(self, '_no_leak', None)
        if cached is None or cached[0] is not self.config:   # replace() validates: once
            cached = self._no_leak = (self.config, self.config.replace(
                beta_tracking_input=0.0, beta_tracking_output=0.0))
        no_leak = cached[1]
        step = bounded_step if self.config.weight_step == 'bounded' else euler_step
        pushed = step(self.network, s.cache, v, s.E_hat, e, no_leak, gain, False,
                      s.norms)
        n = self.network.num_layers
        out = list(new)
        for i in (n - 2, n - 1):
            out[i] = new[i] + (pushed[i] - self.network.W[i])
        return out

    def commit(self, s):
        """Keep the advanced observers."""
        self.x_hat = s.x_hat_new

    def diagnostics(self, s):
        """Return (x - x_hat_l (n-2, p), potentials)."""
        return s.e_hat, s.potentials
