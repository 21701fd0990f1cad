"""
The compiled core step (``core_kernel``): choosing it, warming it up, calling it.

``core_kernel`` (ControllerConfig, read-only): ``numpy`` runs the reference
step (pipeline.StepPipeline.step and the controller's hooks); ``numba`` runs
the same step as one numba-compiled call (dlc_ros.core.kernels) for the
controllers that have one, DeepJacobianController (deep_region,
deep_tracking) and A0 (KnownJacobianController), and is refused with a
ConfigError when numba does not import; ``auto`` (default) is numba when it
imports, else numpy.  Subclasses (A1, ...) and every other controller run
numpy.  numba is optional: without it the package runs numpy, unchanged.

The compile (or the load of numba's on-disk cache) happens when the kernel is
chosen, i.e. in the controller's constructor (:meth:`Kernel.warm_up`), never
on a control step: every array handed to the kernel has the types of the
warm-up call (float64, C order, writeable), copies are made where an input
is not.  The Python around the call is most of a compiled step's time, so
it is kept short: the inputs are checked and packed by one concatenation
(:meth:`Kernel.inputs`; whatever step_inputs would reshape goes to numpy).
A step the kernel cannot finish as the pipeline would (an ERROR, a
latched fault, the closed-form pseudo-inverse handing over to the SVD, eqP1
with m > 3) comes back as None from :meth:`Kernel.step`, having committed
nothing, and the pipeline runs the numpy step instead, so every error
message and latch is the reference's.
"""

import math
import time

import numpy as np

from dlc_ros.contract import Level
from dlc_ros.core.config import ConfigError, ControllerConfig, CORE_KERNELS
from dlc_ros.core.pipeline import StepResult


def numba_problem():
    """Return why the numba kernels cannot run here ('' when they can); imports numba."""
    from dlc_ros.core import kernels
    return kernels.UNAVAILABLE if not kernels.COMPILED else ''


def select(ctrl, name):
    """
    Return (kernel or None, kernel name, note) for controller ``ctrl`` and core_kernel ``name``.

    Raises ConfigError for an unknown name, or for ``numba`` when numba does
    not import; ``auto`` falls back to numpy with the reason in the note
    (also where the kernel does not build).
    """
    if name not in CORE_KERNELS:
        raise ConfigError(f'core_kernel = {name!r} is not one of {list(CORE_KERNELS)}')
    if name == 'numpy':
        return None, 'numpy', 'core_kernel = numpy'
    factory = _factory(ctrl)
    if factory is None:
        return None, 'numpy', f'{type(ctrl).__name__} has no compiled step'
    problem = numba_problem()
    if problem:
        if name == 'numba':
            raise ConfigError(f'core_kernel = numba: {problem}')
        return None, 'numpy', problem
    if ctrl.task_dim != 3 or ctrl.num_joints < 3:
        return None, 'numpy', 'the compiled step needs p = 3 and m >= 3'
    try:
        kernel = factory(ctrl)
    except Exception as exc:  # noqa: BLE001 - auto: a kernel that does not build runs numpy
        if name == 'numba':
            raise
        return None, 'numpy', f'the compiled step did not build ({type(exc).__name__}: {exc})'
    return kernel, 'numba', f'compiled step ready in {kernel.warm_up_seconds:.2f} s'


def _factory(ctrl):
    from dlc_ros.core.baselines.known_jacobian import KnownJacobianController
    from dlc_ros.core.controller import DeepJacobianController
    if type(ctrl) is DeepJacobianController and ctrl.network.num_modules >= 1:
        return DeepKernel
    if type(ctrl) is KnownJacobianController:
        return OracleKernel
    return None


def config_vector(c):
    """Return the kernels' config vector (kernels.C_*) of a ControllerConfig."""
    from dlc_ros.core import kernels as k
    v = np.zeros(k.CONFIG_SIZE)
    values = {
        k.C_TRACKING: c.variant == 'tracking', k.C_TANH: c.activation == 'tanh',
        k.C_KS: c.ks, k.C_KSL: c.ksl,
        k.C_B: c.region_bound, k.C_BL: c.observer_bound, k.C_A: c.sat_width,
        k.C_AL: c.observer_sat_width, k.C_N: c.region_exponent,
        k.C_XIMAX: c.region_error_limit, k.C_SIGTHR: c.damping_sigma_threshold,
        k.C_LMAX: c.damping_max, k.C_VMAX: c.max_joint_velocity,
        k.C_CMDMAX: c.command_norm_limit, k.C_WMAX: c.weight_norm_limit,
        k.C_DTMAX: c.max_step_dt, k.C_ETA: c.eta,
        k.C_PERIOD: c.control_period if c.eta_mode == 'per_step' else 1.0,
        k.C_BOUNDED: c.weight_step == 'bounded', k.C_NU: c.weight_rate_limit,
        k.C_KAPPA: c.learning_gain_limit, k.C_ELIM: c.learning_error_limit,
        k.C_AMI: c.alpha_module_input, k.C_AMO: c.alpha_module_output,
        k.C_ATI: c.alpha_tracking_input, k.C_ATO: c.alpha_tracking_output,
        k.C_BMI: c.beta_module_input, k.C_BMO: c.beta_module_output,
        k.C_BTI: c.beta_tracking_input, k.C_BTO: c.beta_tracking_output,
        k.C_MODULES: c.estimated_error_learning, k.C_FLOOR: c.jacobian_sigma_floor,
        k.C_PHI: c.robust_boundary_layer, k.C_PHISTEPS: c.robust_layer_steps}
    for i, value in values.items():
        v[i] = float(value)
    return v


def _kernel_array(a):
    """Return a as the kernels' array type (float64, C order, writeable), copied if not."""
    if a.dtype == np.float64 and a.flags.c_contiguous and a.flags.writeable:
        return a
    return np.array(a, dtype=np.float64, order='C')


def _reason(ctrl, dt, s3, damped, scaled):
    """Return the WARN reasons of a good step, as pipeline.StepPipeline.step words them."""
    c = ctrl.config
    if not (damped or scaled or dt > c.max_step_dt):
        return ''
    reasons = []
    if dt > c.max_step_dt:
        reasons.append(f'dt = {dt:.4g} s clamped to max_step_dt = {c.max_step_dt}')
    if damped:
        reasons.append(f'near singularity (sigma_min {s3:.3g} m/rad): damped')
    if scaled:
        reasons.append('joint velocity limit: command scaled')
    return '; '.join(reasons)


class Kernel:
    """Common part of the compiled steps: the config vector, warm-up timing."""

    def __init__(self, ctrl):
        """Keep the controller, allocate the scratch arrays and warm up (compile or load)."""
        from dlc_ros.core import kernels
        self.k = kernels
        self.ctrl = ctrl
        self.m, self.p = ctrl.num_joints, ctrl.task_dim
        self._inp_shape = (2 * self.m + 3 * self.p,)
        self.info = np.zeros(self.info_size())
        self._cfg_of, self._cfg = None, None
        #: Steps asked of the kernel, and those it handed back to the numpy step.
        self.calls = self.fallbacks = 0
        t0 = time.perf_counter()
        self.warm_up()
        self.warm_up_seconds = time.perf_counter() - t0

    def cfg(self):
        """Return the config vector of the controller's current config (rebuilt on change)."""
        c = self.ctrl.config
        if c is not self._cfg_of:
            self._cfg_of, self._cfg = c, config_vector(c)
        return self._cfg

    def info_size(self):
        """Return the length of the kernel's info vector."""
        return self.k.INFO_SIZE

    def warm_up(self):
        """Call the kernel once with this controller's types (compiles or loads the cache)."""
        raise NotImplementedError

    def begin(self, ready, q, qdot, x, x_d, xdot_d, dt, t):
        """Count a step; return :meth:`inputs`, or None (a fallback: the numpy step runs)."""
        self.calls += 1
        args = self.inputs(q, qdot, x, x_d, xdot_d, dt, t) if ready else None
        if args is None:
            self.fallbacks += 1
        return args

    def inputs(self, q, qdot, x, x_d, xdot_d, dt, t):
        """
        Return (inp, dt, t, kp) for the kernel, or None: not what step_inputs takes as is.

        inp = (q, qdot, x, x_d, xdot_d) as one new float64 array: the shapes
        step_inputs accepts unchanged ((m,), (p,) sequences); anything it
        would reshape or refuse goes to the numpy step.
        """
        m, p = self.m, self.p
        try:
            inp = np.concatenate((q, qdot, x, x_d, xdot_d), dtype=np.float64)
            if (inp.shape != self._inp_shape or len(q) != m or len(qdot) != m
                    or len(x) != p or len(x_d) != p):
                return None
            dt, t = float(dt), float(t)
        except (TypeError, ValueError):
            return None
        return inp, dt, t, self.ctrl.kp_at(t) if math.isfinite(t) else math.nan


class OracleKernel(Kernel):
    """A0's step (KnownJacobianController) in kernels.oracle_step."""

    def warm_up(self):
        """Call oracle_step once on a zero state."""
        self._J_shape = (self.p, self.m)
        m, p = self.m, self.p
        self.k.oracle_step(np.zeros(2 * m + 3 * p), np.eye(p, m), 0.002, 0.0, 1.0, self.cfg(),
                           np.zeros(m), np.zeros(p), np.zeros(1), self.info)

    def step(self, q, qdot, x, x_d, xdot_d, dt, t):
        """Return A0's StepResult, or None: run the numpy step."""
        ctrl = self.ctrl
        args = self.begin(not ctrl.fault, q, qdot, x, x_d, xdot_d, dt, t)
        if args is None:
            return None
        inp, dt, t, kp = args
        if type(q) is not np.ndarray or q.dtype != np.float64 or q.shape != (self.m,):
            q = inp[:self.m].copy()       # what step_inputs would have made of it
        # KnownJacobianController.jacobian, its conversions only where needed
        J = ctrl.jacobian_fn(q)
        if type(J) is not np.ndarray or J.dtype != np.float64 or J.shape != self._J_shape:
            J = np.asarray(J, dtype=float).reshape(self._J_shape)
        flags = J.flags
        if not (flags.c_contiguous and flags.writeable):
            J = np.array(J, order='C')
        qcmd, dx, pots, info = np.empty(self.m), np.empty(self.p), np.empty(1), self.info
        self.k.oracle_step(inp, J, dt, t, kp, self.cfg(), qcmd, dx, pots, info)
        code, s1, _, s3, damped, scaled, _ = info.tolist()
        if code:
            self.fallbacks += 1
            return None
        reason = _reason(ctrl, dt, s3, damped, scaled)
        return StepResult(qcmd, True, Level.WARN if reason else Level.OK, reason, J, dx,
                          ctrl._no_errors, kp, pots, s1 / s3 if s3 > 0.0 else math.inf,
                          bool(damped), bool(scaled), np.zeros(0), False)


class DeepKernel(Kernel):
    """The deep controller's step (DeepJacobianController) in kernels.deep_step."""

    def __init__(self, ctrl):
        """Allocate the forward pass, error and update scratch arrays; warm up."""
        net = ctrl.network
        self.n, self.L = net.num_layers, net.num_modules
        self._checked = ()
        # what the last committed step left: (its arrays, W, Wo, their norms), x_hat
        self._last, self._x_hat = None, None
        super().__init__(ctrl)

    def info_size(self):
        """Return the length of deep_step's info vector (with norms and flags)."""
        return self.k.INFO_SIZE + 2 * (self.n + self.L)

    def _call(self, inp, dt, t, kp, learning, W, Wo, norms, x_hat):
        """Call deep_step; return its fresh outputs (qcmd, J, dx, e_hat, x_hat, pots, W, Wo)."""
        m, p, L = self.m, self.p, self.L
        out = (np.empty(m), np.empty((p, m)), np.empty(p), np.empty((L, p)),
               np.empty((L, p)), np.empty(L + 1), tuple([np.empty(w.shape) for w in W]),
               tuple([np.empty(w.shape) for w in Wo]))
        self.k.deep_step(inp, dt, t, kp, learning, W, Wo, norms, x_hat, self.cfg(), *out,
                         self.info)
        return out

    def warm_up(self):
        """Call deep_step once on the controller's weights at a zero state (nothing kept)."""
        net, m, p = self.ctrl.network, self.m, self.p
        W, Wo, _ = self._weights(net.arrays())
        self._call(np.zeros(2 * m + 3 * p), 0.002, 0.0, 1.0, True, W, Wo,
                   np.ones(self.n + self.L), np.zeros((self.L, p)))

    def _weights(self, arrays):
        """
        Return (W, Wo, own): tuples of the kernels' array type, copied only where needed.

        own: the arrays handed over are ``arrays`` themselves (no copy).
        """
        own = len(arrays) == len(self._checked) and all(map(_same, arrays, self._checked))
        if not own:
            fit = [_kernel_array(a) for a in arrays]
            own = all(map(_same, fit, arrays))
            if own:
                self._checked = tuple(arrays)
            arrays = fit
        n = self.n
        return tuple(arrays[:n]), tuple(arrays[n:]), own

    def step(self, q, qdot, x, x_d, xdot_d, dt, t):
        """Return the deep controller's StepResult, or None: run the numpy step."""
        ctrl = self.ctrl
        args = self.begin(not ctrl.fault and ctrl._observers_ready, q, qdot, x, x_d, xdot_d,
                          dt, t)
        if args is None:
            return None
        inp, dt, t, kp = args
        params = ctrl.parameters()
        last = self._last
        if last is not None and all(map(_same, params, last[0])):
            W, Wo, own = last[1], last[2], True   # the arrays this kernel committed
            norms = np.array(last[3])
        else:
            norms = np.array(ctrl._norms(params))
            W, Wo, own = self._weights(params)
        x_hat = ctrl.x_hat
        if x_hat is not self._x_hat:
            x_hat = _kernel_array(x_hat)
        qcmd, J, dx, e_hat, x_hat_new, pots, newW, newWo = self._call(
            inp, dt, t, kp, bool(ctrl.learning_enabled), W, Wo, norms, x_hat)
        info = self.info.tolist()
        code, s1, _, s3, damped, scaled, learned = info[:self.k.INFO_SIZE]
        if code:
            self.fallbacks += 1
            return None
        if learned:
            o, N = self.k.INFO_SIZE, self.n + self.L
            new = [a if ch else old
                   for a, old, ch in zip(newW + newWo, params, info[o + N:])]
            ctrl.set_parameters(new)
            new_norms = info[o:o + N]
            ctrl._norm_arrays, ctrl._norm_values = tuple(new), new_norms
            if own:                   # the new arrays are the kernel's or checked ones
                self._checked = ctrl._norm_arrays
                self._last = (self._checked, tuple(new[:self.n]), tuple(new[self.n:]),
                              new_norms)
        ctrl.x_hat = self._x_hat = x_hat_new
        reason = _reason(ctrl, dt, s3, damped, scaled)
        return StepResult(qcmd, True, Level.WARN if reason else Level.OK, reason, J, dx,
                          e_hat, kp, pots, s1 / s3 if s3 > 0.0 else math.inf, bool(damped),
                          bool(scaled), norms, bool(learned))


def _same(a, b):
    return a is b


def warm_cache(hidden_sizes=((24, 24, 24),)):
    """
    Compile (or load) the kernels for A0 and the deep networks of ``hidden_sizes``.

    Return {what: seconds}; {} where numba does not import.  The first
    compile on a machine takes seconds (docs/realtime.md), every later
    process loads numba's cache; run it (``python -m
    dlc_ros.core.compiled_step``) after installing so that no controller
    start pays the compile.
    """
    if numba_problem():
        return {}
    from dlc_ros.core.baselines.known_jacobian import KnownJacobianController
    from dlc_ros.core.controller import DeepJacobianController
    config = ControllerConfig(core_kernel='numba')
    out = {}
    t0 = time.perf_counter()
    KnownJacobianController(config, 3, 3, jacobian_fn=lambda q: np.eye(3))
    out['A0'] = time.perf_counter() - t0
    for sizes in hidden_sizes:
        t0 = time.perf_counter()
        DeepJacobianController(config.replace(hidden_sizes=tuple(sizes)))
        out[f'deep {tuple(sizes)}'] = time.perf_counter() - t0
    return out


if __name__ == '__main__':
    problem = numba_problem()
    print(f'core_kernel numba: {problem}' if problem else ', '.join(
        f'{k} {v:.2f} s' for k, v in warm_cache().items()))
