"""
The one step pipeline every controller runs (the deep controller and each baseline).

:meth:`StepPipeline.step` runs, in this order, for every controller:

1. **input gate**: shapes and types, a latched fault short-circuits, finite
   inputs, dt > 0 (bad input is an ERROR that does not latch);
2. **parameter guard**: the norm of every learned array against
   ``weight_norm_limit`` (a loaded or set file over it latches an ERROR);
3. **estimate** J_hat (p, m) -- hook :meth:`StepPipeline.estimate`; a
   non-finite estimate latches an ERROR, except where the Jacobian is an
   input (``jacobian_is_input``: the true Jacobian of A0);
4. **control law** with the damped pseudo-inverse (dlc_ros.core.safety) --
   hook :meth:`StepPipeline.command`, e.g. eq16 / eq16a;
5. **safety**: command finiteness and ``command_norm_limit`` (both latch),
   whole-vector scaling to ``max_joint_velocity``;
6. **learn**: hook :meth:`StepPipeline.observe` (e.g. the observers eq1),
   then, if learning is on, :meth:`StepPipeline.learn` returns the new
   parameters computed from the same pre-update ones; dt is clamped to
   ``max_step_dt`` (WARN); a non-finite or over-limit update latches an
   ERROR and nothing is committed; otherwise :meth:`StepPipeline.commit`.

Nothing is committed on ERROR (parameters and observer states stay, qdot is
zero).  Latched faults clear by :meth:`StepPipeline.clear_fault`, and by
loading or re-initialising the parameters.

``core_kernel`` (:meth:`StepPipeline.select_kernel`): a controller with a
compiled step (dlc_ros.core.compiled_step: the deep controller and A0) runs
all of the above as one numba call when numba imports; any step that call
cannot finish as this one would (an ERROR, a hand-over to the SVD) runs
this numpy step instead.  This module stays the reference.

A controller declares what it can do in ``capabilities`` (:data:`WEIGHTS_FILE`
save/load, :data:`LEARNING` on/off, :data:`REINITIALISE`) and registers
itself with its needs in dlc_ros.core.registry.
"""

import dataclasses
import math
from operator import mul

import numpy as np

from dlc_ros.contract import Level
from dlc_ros.core.config import ConfigError, ControllerConfig
from dlc_ros.core.error_functions import kp_ramp
from dlc_ros.core.safety import (all_finite, condition_number, damped_pinv_p3,
                                 damped_pinv_svd, input_problem, scale_to_velocity_limit,
                                 step_inputs)

OK, WARN, ERROR = Level.OK, Level.WARN, Level.ERROR

#: Capabilities (``StepPipeline.capabilities``).
WEIGHTS_FILE = 'weights_file'      # save(path, metadata) / load(path)
LEARNING = 'learning'              # learning_enabled switches something on
REINITIALISE = 'reinitialise'      # reset_learning() re-draws the initial parameters


@dataclasses.dataclass(slots=True)
class StepResult:
    """
    Outcome of one step; diagnostic arrays are NaN where not computed (ERROR).

    qdot (m,) command (zeros unless ok); jacobian (p, m); tracking_error (p,)
    x - x_d; estimated_errors (L, p) x - x_hat_l of the L estimated-error
    modules (L = 0 without modules); potentials (L + 1,)
    [P(dx_hat_1)..P(dx_hat_L), P(dx)]; weight_norms one per learned array
    (parameter_names order) of the parameters that produced the command
    (before this step's update); cond = cond(J_hat).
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
        """Return the values of the controller's learning_state_labels()."""
        return np.array(self.weight_norms.tolist() + [self.kp] + self.potentials.tolist()
                        + [self.cond, float(self.damped), float(self.velocity_scaled),
                           float(self.learning_applied)])


class Step:
    """
    The working values of one step, handed to the hooks.

    Inputs q, qdot (m,), x, x_d, xdot_d (p,), dt, t; then norms (floats, one
    per parameter array, before the update), kp, dx = x - x_d,
    dt_learn = min(dt, max_step_dt), J (p, m), J_pinv (m, p), sv (singular
    values, descending: a tuple or an array), damped, qdot_cmd; J_rows and
    pinv_rows are J and J_pinv as lists of rows of floats (the short
    vectors of a step are cheaper in floats than in numpy).  J_pinv is made
    from pinv_rows when a hook first asks for it.  A hook may add its own
    attributes (e.g. a forward pass) for the later hooks of the same step.
    """

    __slots__ = ('q', 'qdot', 'x', 'x_d', 'xdot_d', 'dt', 't', 'norms', 'kp', 'dx', 'dt_learn',
                 'J', 'J_rows', 'pinv_rows', '_pinv', 'sv', 'damped', 'qdot_cmd', '__dict__')

    @property
    def J_pinv(self):
        """Return the damped pseudo-inverse (m, p) as an array."""
        P = self._pinv
        if P is None:
            P = self._pinv = np.array(self.pinv_rows)
        return P

    @J_pinv.setter
    def J_pinv(self, value):
        self._pinv = value


class StepPipeline:
    """Base class of every controller: the shared step and its safety (module doc)."""

    #: Short name used by the benchmark table.
    name = 'controller'
    #: What the controller can do (WEIGHTS_FILE, LEARNING, REINITIALISE).
    capabilities = frozenset()
    #: True when the Jacobian comes from outside (A0): a bad one is bad input, no latch.
    jacobian_is_input = False
    #: Settings that must not change at run time (set_config refuses them).
    structural_settings = ()
    #: Number of estimated-error modules (topics estimated_error/l*).
    num_modules = 0

    def __init__(self, config=None, num_joints=3, task_dim=3):
        """Keep the validated config (gains, limits, k_p schedule) and the sizes."""
        self.config = (config or self.default_config()).validate()
        self.num_joints = int(num_joints)
        self.task_dim = int(task_dim)
        self.learning_enabled = self.config.learning_enabled
        self.fault = ''
        self._step = Step()
        self._no_errors = np.zeros((0, self.task_dim))
        self._norm_arrays = ()
        self._norm_values = []
        self._fast = None
        #: The step that runs (``numpy`` or ``numba``) and why (select_kernel).
        self.core_kernel, self.core_kernel_note = 'numpy', 'no compiled step'

    @staticmethod
    def default_config():
        """Return the config used when none is given (the paper's tracking gains)."""
        return ControllerConfig.tracking()

    # ------------------------------------------------------------ interface
    def reset(self, x):
        """Start a new run at measured position x (p,); learned state is kept; True."""
        return True

    def jacobian(self, q):
        """Return the current Jacobian estimate at q (m,), shape (p, m)."""
        raise NotImplementedError

    def parameters(self):
        """Return the learned parameters as a list of arrays (norm-guarded)."""
        return []

    def parameter_names(self):
        """Return one name per array of :meth:`parameters`."""
        return [f'P{i + 1}' for i in range(len(self.parameters()))]

    def set_parameters(self, arrays):
        """Replace the learned parameters (same layout as :meth:`parameters`)."""
        if arrays:
            raise NotImplementedError(f'{self.name} has no parameters to set')

    def clear_fault(self):
        """Clear a latched fault (parameters are kept)."""
        self.fault = ''

    def select_kernel(self, name):
        """
        Choose the step's implementation (``core_kernel``: auto, numpy or numba); return it.

        numba compiles (or loads its cache) here, not on a step; ConfigError
        for numba when numba does not import (dlc_ros.core.compiled_step).
        """
        if name == 'numpy':               # the reference: no numba import at all
            self._fast, self.core_kernel, self.core_kernel_note = None, 'numpy', \
                'core_kernel = numpy'
        else:
            from dlc_ros.core import compiled_step
            self._fast, self.core_kernel, self.core_kernel_note = compiled_step.select(
                self, name)
        # the compiled step answers ctrl.step itself (a Python call less per step) and
        # runs reference_step where it cannot finish
        self.__dict__.pop('step', None)
        if self._fast is not None:
            self.step = self._fast.step
        return self.core_kernel

    def set_config(self, config):
        """Switch to a new validated config; ConfigError if a structural setting changes."""
        config.validate()
        for name in self.structural_settings + ('core_kernel',):
            if getattr(config, name) != getattr(self.config, name):
                raise ConfigError(f'{name} is read-only at run time '
                                  f'({getattr(self.config, name)!r} -> '
                                  f'{getattr(config, name)!r})')
        self.config = config

    def save(self, path, metadata=None):
        """Write a weights file (capability WEIGHTS_FILE)."""
        raise NotImplementedError(f'{self.name} has no weights file')

    def load(self, path):
        """Load a weights file (capability WEIGHTS_FILE)."""
        raise NotImplementedError(f'{self.name} has no weights file')

    def reset_learning(self):
        """Re-draw the initial parameters (capability REINITIALISE)."""
        raise NotImplementedError(f'{self.name} cannot re-initialise')

    def start_from_jacobian(self, J):
        """Take J (p, m) as the initial estimate (need registry.INITIAL_JACOBIAN)."""
        raise NotImplementedError(f'{self.name} does not start from a given Jacobian')

    def learning_state_labels(self):
        """Return the labels of StepResult.learning_state(), in order."""
        return ([f'weight_norm/{n}' for n in self.parameter_names()] + ['kp']
                + [f'potential/l{i + 1}' for i in range(self.num_modules)]
                + ['potential/tracking', 'cond', 'damped', 'velocity_scaled',
                   'learning_applied'])

    # ----------------------------------------------------------------- hooks
    def estimate(self, s):
        """Return J_hat (p, m) for step s (default: :meth:`jacobian` at s.q)."""
        return self.jacobian(s.q)

    def command(self, s):
        """Return qdot (m,) from s.J, s.J_pinv (default: resolved rate J^+ (xdot_d - k_p dx))."""
        kp = s.kp
        v = [a - kp * b for a, b in zip(s.xdot_d.tolist(), s.dx.tolist())]
        return np.array([sum(map(mul, row, v)) for row in s.pinv_rows])

    def observe(self, s):
        """Advance (without committing) any observer state; runs with learning on or off."""

    def learn(self, s):
        """Return the new parameters (list, :meth:`parameters` layout) or None (no change)."""
        return None

    def commit(self, s):
        """Commit the step's non-parameter state (observers, last sample)."""

    def diagnostics(self, s):
        """Return (estimated_errors (L, p), potentials (L + 1,)) of a good step."""
        return self._no_errors, np.array([0.5 * float(np.dot(s.dx, s.dx))])

    # ------------------------------------------------------------------ step
    def kp_at(self, t):
        """
        Return k_p = k_pl at time t (s) on the trajectory clock.

        The Section 4 ramp from kp_ramp_start_time on; before it (the moves to
        the first lap, which the paper does not have) the stated
        ``kp_before_ramp`` gain: kp_final or kp_initial.
        """
        c = self.config
        t_ramp = t - c.kp_ramp_start_time
        if t_ramp < 0.0 and c.kp_before_ramp == 'final':
            return c.kp_final
        return kp_ramp(t_ramp, c.kp_initial, c.kp_final, c.kp_ramp_duration)

    def _norms(self, arrays):
        """Return the Frobenius norms (floats) of ``arrays``, cached per array object."""
        cached = self._norm_arrays
        if len(cached) == len(arrays) and all(map(_same, cached, arrays)):
            return self._norm_values
        self._norm_arrays = tuple(arrays)
        self._norm_values = [math.sqrt(np.vdot(a, a)) for a in arrays]
        return self._norm_values

    def _error(self, reason, kp=math.nan, latch=False, norms=None):
        if latch:
            self.fault = reason
        m, p, L = self.num_joints, self.task_dim, self.num_modules
        if norms is None:
            norms = [math.sqrt(np.vdot(a, a)) for a in self.parameters()]
        nan = np.full
        return StepResult(np.zeros(m), False, ERROR, reason, nan((p, m), np.nan),
                          nan(p, np.nan), nan((L, p), np.nan), kp, nan(L + 1, np.nan),
                          math.nan, False, False, np.array(norms, dtype=float))

    def step(self, q, qdot, x, x_d, xdot_d, dt, t):
        """
        Run one control (+ learning) step; return a StepResult.

        q, qdot (m,) rad, rad/s (measured); x, x_d (p,) m; xdot_d (p,) m/s;
        dt (s) since the previous step (> 0); t (s) since the current
        trajectory started (k_p ramp clock).  With a compiled step
        (:meth:`select_kernel`) the kernel's step answers, which runs
        :meth:`reference_step` for any step it cannot finish.
        """
        fast = self._fast
        if fast is not None:
            return fast.step(q, qdot, x, x_d, xdot_d, dt, t)
        return self.reference_step(q, qdot, x, x_d, xdot_d, dt, t)

    def reference_step(self, q, qdot, x, x_d, xdot_d, dt, t):
        """Run the numpy step (the reference, module doc); arguments as :meth:`step`."""
        c = self.config
        try:
            q, qdot, x, x_d, xdot_d, dt, t = step_inputs(self.num_joints, self.task_dim,
                                                         q, qdot, x, x_d, xdot_d, dt, t)
        except (TypeError, ValueError) as exc:
            return self._error(f'bad input shape or type: {exc}')
        if self.fault:
            return self._error(f'latched fault: {self.fault}')
        problem = input_problem(q, qdot, x, x_d, xdot_d, dt, t)
        if problem:
            return self._error(problem)
        params = self.parameters()
        norms = self._norms(params)
        bad = _over_limit(norms, c.weight_norm_limit, self.parameter_names)
        if bad:
            return self._error(bad, latch=True, norms=norms)

        s = self._step
        s.q, s.qdot, s.x, s.x_d, s.xdot_d, s.dt, s.t = q, qdot, x, x_d, xdot_d, dt, t
        s.norms = norms
        s.kp = kp = self.kp_at(t)
        s.dx = x - x_d
        s.dt_learn = dt if dt <= c.max_step_dt else c.max_step_dt

        # estimate J_hat, then the control law on its damped pseudo-inverse
        J = self.estimate(s)
        if type(J) is not np.ndarray or J.dtype != np.float64:
            J = np.asarray(J, dtype=float)
        if J.ndim == 2:
            rows = J.tolist()
            finite = math.isfinite(sum(map(sum, rows)))
        else:
            rows, finite = None, all_finite(J)
        if not finite:
            return self._error('non-finite Jacobian estimate', kp,
                               latch=not self.jacobian_is_input, norms=norms)
        s.J, s.J_rows = J, rows
        fast = (damped_pinv_p3(rows, c.damping_sigma_threshold, c.damping_max)
                if self.task_dim == 3 and J.shape == (3, self.num_joints) and J.shape[1] >= 3
                else None)
        if fast is not None:
            s.pinv_rows, s.sv, s.damped = fast
            s._pinv = None
        else:       # the general path: other shapes, or beyond the closed form's accuracy
            s._pinv, s.sv, s.damped = damped_pinv_svd(J, c.damping_sigma_threshold,
                                                      c.damping_max)
            s.pinv_rows = s._pinv.tolist()
        qdot_cmd = self.command(s)

        # safety: divergence guards latch, the velocity limit scales the whole vector
        values = qdot_cmd.tolist()
        sq = 0.0
        for v in values:
            sq += v * v
        cmd_norm = math.sqrt(sq)
        if not math.isfinite(cmd_norm):
            return self._error('non-finite joint velocity command', kp, latch=True,
                               norms=norms)
        if cmd_norm > c.command_norm_limit:
            return self._error(f'command norm {cmd_norm:.4g} rad/s exceeds '
                               f'command_norm_limit = {c.command_norm_limit}', kp,
                               latch=True, norms=norms)
        qdot_cmd, scaled = scale_to_velocity_limit(qdot_cmd, c.max_joint_velocity, values)
        s.qdot_cmd = qdot_cmd

        # learn from the same pre-update parameters; nothing is committed on ERROR
        self.observe(s)
        reasons = []
        if dt > c.max_step_dt:
            reasons.append(f'dt = {dt:.4g} s clamped to max_step_dt = {c.max_step_dt}')
        learned = False
        if self.learning_enabled:
            new = self.learn(s)
            if new is not None:
                new_norms = [v if a is old else math.sqrt(np.vdot(a, a))
                             for a, old, v in zip(new, params, norms)]
                if not all(map(math.isfinite, new_norms)):
                    return self._error('weight update produced non-finite values '
                                       '(rejected, weights kept)', kp, latch=True,
                                       norms=norms)
                bad = _over_limit(new_norms, c.weight_norm_limit, self.parameter_names)
                if bad:
                    return self._error(bad + ' after update (rejected, weights kept)', kp,
                                       latch=True, norms=norms)
                self.set_parameters(new)
                self._norm_arrays, self._norm_values = tuple(self.parameters()), new_norms
                learned = True
        self.commit(s)

        if s.damped:
            reasons.append(f'near singularity (sigma_min {s.sv[-1]:.3g} m/rad): damped')
        if scaled:
            reasons.append('joint velocity limit: command scaled')
        errors, potentials = self.diagnostics(s)
        return StepResult(qdot_cmd, True, WARN if reasons else OK, '; '.join(reasons), J,
                          s.dx, errors, kp, potentials, condition_number(s.sv), s.damped,
                          scaled, np.array(norms), learned)


def _same(a, b):
    return a is b


def _over_limit(norms, limit, names):
    """Return a reason naming the first array whose norm is non-finite or > limit."""
    for i, v in enumerate(norms):
        if not v <= limit:
            return (f'weight norm of {names()[i]} = {v:.4g} exceeds '
                    f'weight_norm_limit = {limit}')
    return ''
