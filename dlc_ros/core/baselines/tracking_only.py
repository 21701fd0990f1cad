r"""
A5: the deep column network learning from the tracking error only.

The same per-column network as the deep controller (eq000, eq0000;
:class:`dlc_ros.core.network.ColumnNetworks`), but without the
estimated-error modules or their observers (eq1, eq9, eq10): every layer
is updated from the tracking error term E alone (E = Delta x for the
tracking variant, the region error Delta xi for the region variant, as in
eq25/eq261 vs eq25a/eq261a):

- output layer W_n: eq261 / eq261a (``update_laws.output_layer_rate``);
- layer n-1: eq25 / eq25a (``update_laws.input_layer_rate``);
- layers l < n-1: the eq25 term back-propagated through the network,

  .. math::

      \delta_{n-1,k} = \Phi'^T_{n-1,k} \hat W^T_{nk} E,\quad
      \delta_{lk} = \sigma'(u_{lk}) \odot \hat W^T_{l+1,k}\delta_{l+1,k},\quad
      \dot{\hat W}_{lk} = \alpha(\delta_{lk} z^T_{l-1,k} - \beta\|E\|\hat W_{lk})

  i.e. the gradient of E^T J_hat(q) qdot in W_lk, which for l = n-1 is
  exactly eq25's first term.

Gains: alpha_tracking_input / beta_tracking_input for every layer below
the output, alpha_tracking_output / beta_tracking_output for it, all
scaled by eta as in the core (``eta_mode``) and integrated by the same
``weight_step`` (Euler or update_laws.bounded_array_step, eqB2-eqB4).
Control law eq16 / eq16a (with the deep controller's boundary layer eqS1,
``robust_boundary_layer``).  The deep controller's protections apply the
same way (same settings): ``learning_error_limit``, ``learning_gain_limit``
(eqB4) and the sigma floor ``jacobian_sigma_floor`` (eqP1, on the tracking
layers W_{n-1}, W_n as in the deep controller;
:meth:`TrackingOnlyDeepController._step_weights`).
The estimated-error heads Wo stay in the network (so weights files of the
deep controller load) but are unused.
"""

import numpy as np

from dlc_ros.core import registry
from dlc_ros.core.control_law import control_command_rows, error_terms, layer_width
from dlc_ros.core.network import network_from_config, STRUCTURAL_SETTINGS
from dlc_ros.core.pipeline import LEARNING, REINITIALISE, StepPipeline, WEIGHTS_FILE
from dlc_ros.core.update_laws import (bounded_array_step, input_layer_rate, learning_time,
                                      limit_error, output_layer_rate, sigma_floor_push)
from dlc_ros.core.weights_io import load_weights, save_weights


@registry.register('tracking_only', 'the deep network learning from the tracking error '
                   'only (loads weights_file)', label='A5_tracking_only', order=70)
class TrackingOnlyDeepController(StepPipeline):
    """Deep column network, all layers updated by the tracking error (A5)."""

    name = 'A5_tracking_only'
    capabilities = frozenset({WEIGHTS_FILE, LEARNING, REINITIALISE})
    structural_settings = STRUCTURAL_SETTINGS

    def __init__(self, config=None, num_joints=3, task_dim=3, weights_file=None):
        """Create the network (random, seeded by config.init_seed); load ``weights_file``."""
        super().__init__(config, num_joints, task_dim)
        self.reset_learning()
        if weights_file:
            self.load(weights_file)

    def reset_learning(self):
        """Re-create the random initial weights and clear a latched fault."""
        self.network = network_from_config(self.config, self.num_joints, self.task_dim)
        self.fault = ''

    def jacobian(self, q):
        """Return J_hat(q) (p, m) (eq0000)."""
        return self.network.jacobian(np.asarray(q, dtype=float))

    def parameters(self):
        """Return the layer weights W_1..W_n (the unused heads Wo excluded)."""
        return list(self.network.W)

    def parameter_names(self):
        """Return ['W1', ..., 'Wn']."""
        return [f'W{i + 1}' for i in range(self.network.num_layers)]

    def set_parameters(self, arrays):
        """Replace W_1..W_n."""
        self.network.W = [np.array(a, dtype=float) for a in arrays]

    def save(self, path, metadata=None):
        """Write a weights file (dlc_ros.core.weights_io format)."""
        meta = {'variant': self.config.variant, 'baseline': self.name}
        meta.update(metadata or {})
        return save_weights(path, self.network, meta)

    def load(self, path):
        """Load a weights file (e.g. the deep controller's pre-trained weights)."""
        meta = load_weights(path, self.network)
        self.fault = ''
        return meta

    def estimate(self, s):
        """Forward pass at q: J_hat (eq0000)."""
        s.cache = self.network.forward(s.q)
        return s.cache.jacobian

    def command(self, s):
        """Return eq16 / eq16a; the error term E is kept for the update."""
        c = self.config
        E, S = error_terms(s.dx, c.variant, c.region_bound, c.sat_width, c.region_exponent,
                           layer_width(c, s.dt))
        s.E = E
        return control_command_rows(s.J_rows, s.pinv_rows, s.xdot_d.tolist(), E.tolist(),
                                    S.tolist(), s.kp, c.ks)

    def learn(self, s):
        """Return W_1..W_n after one weight step of the tracking-error laws (module doc)."""
        c = self.config
        E = limit_error(s.E, c.learning_error_limit)      # learning_error_limit (0: E)
        gain = learning_time(s.dt_learn, c)                 # eta per step, eqB6
        new = self._step_weights(s.cache, s.qdot, E, gain)
        floor = c.jacobian_sigma_floor
        if floor > 0.0 and s.sv[-1] < floor:                            # eqP1
            e, v = sigma_floor_push(s.J, floor)
            pushed = self._step_weights(s.cache, v, e, gain, leakage=False, lower_layers=False)
            n = self.network.num_layers
            for i in (n - 2, n - 1):                   # the tracking layers, as the deep one
                new[i] = new[i] + (pushed[i] - self.network.W[i])
        return new

    def _step_weights(self, cache, qdot, E, gain, leakage=True, lower_layers=True):
        r"""
        Return W_1..W_n after one step of the gradient of E^T J_hat(q) qdot in the W_l.

        ``leakage`` False drops the alpha beta |E| W terms; ``lower_layers``
        False leaves W_1..W_{n-2} as they are.  With E = the (limited)
        tracking error term and qdot the measured joint velocity this is
        A5's law (module doc).  With (u, sigma_min, v) the smallest singular
        triple of J_hat(q), E = (sigma_f - sigma_min) u, qdot = v and no
        leakage, its tracking layers W_{n-1}, W_n are the deep controller's
        sigma floor (eqP1, controller.DeepJacobianController._raise_sigma_min,
        applied while sigma_min < ``jacobian_sigma_floor`` sigma_f):
        sigma_min = u^T J_hat v, so this is its gradient.  Why A5 gets it:
        A5 is the deep network without the estimated-error modules, so deep
        vs A5 must differ by the modules only, not by the protections
        (docs/sensing.md: A5 under the camera condition).
        """
        c, net = self.config, self.network
        n = net.num_layers
        W = net.W
        e_norm = float(np.sqrt(np.dot(E, E)))
        bo = c.beta_tracking_output if leakage else 0.0
        bi = c.beta_tracking_input if leakage else 0.0
        # (alpha G, alpha beta |E|) of every layer: the rate is alpha G - alpha beta |E| W.
        laws = [None] * n
        laws[n - 1] = (output_layer_rate(W[n - 1], cache.z[n - 1], cache.dz[n - 1],
                                         cache.u[n - 1], qdot, E, c.alpha_tracking_output, 0.0),
                       c.alpha_tracking_output * bo * e_norm)
        leak = c.alpha_tracking_input * bi * e_norm
        laws[n - 2] = (input_layer_rate(W[n - 2], W[n - 1], cache.z[n - 2], cache.dz[n - 1],
                                        qdot, E, c.alpha_tracking_input, 0.0), leak)
        delta = cache.dz[n - 1] * qdot[:, None] * np.matmul(E, W[n - 1])     # (m, h_{n-1})
        for i in range(n - 3, -1, -1) if lower_layers else ():   # W[i] feeds u[i + 1]
            delta = cache.dz[i + 1] * np.einsum('kab,ka->kb', W[i + 1], delta)
            z_prev = cache.z[i]
            grad = (delta[:, :, None] * (z_prev[None, None, :] if z_prev.ndim == 1
                                         else z_prev[:, None, :]))
            laws[i] = (c.alpha_tracking_input * grad, leak)
        if c.weight_step == 'bounded':                 # same weight_step as the deep controller
            alphas = [c.alpha_tracking_input] * (n - 1) + [c.alpha_tracking_output]
            return [w if law is None else
                    bounded_array_step(w, law[0], law[1], gain, c.weight_rate_limit,
                                       c.learning_gain_limit, a, e_norm)
                    for w, law, a in zip(W, laws, alphas)]
        return [w if law is None else w + gain * (law[0] - law[1] * w)
                for w, law in zip(W, laws)]
