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
(:meth:`Kernel.inputs`; whatever step_inputs would reshape goes to numpy),
the kernel is one call (kernels.deep_entry / oracle_entry: k_p, the step
and, for the deep controller, its commit in place on arrays the kernel
owns, see :class:`DeepKernel`) that writes one new output vector, and the
StepResult (:class:`CompiledStepResult`) reads its fields from that vector
when they are asked for.
A step the kernel cannot finish as the pipeline would (an ERROR, a
latched fault, the closed-form pseudo-inverse handing over to the SVD, eqP1
with m > 3) comes back as None from :meth:`Kernel.step`, having committed
nothing, and the pipeline runs the numpy step instead, so every error
message and latch is the reference's.
"""

import math
from operator import is_
import time

import numpy as np

from dlc_ros.contract import Level
from dlc_ros.core.config import ConfigError, ControllerConfig, CORE_KERNELS
from dlc_ros.core.pipeline import StepResult
from dlc_ros.core.safety import as_vector

_F64 = np.dtype(np.float64)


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
        k.C_PHI: c.robust_boundary_layer, k.C_PHISTEPS: c.robust_layer_steps,
        k.C_KPI: c.kp_initial, k.C_KPF: c.kp_final, k.C_KPDUR: c.kp_ramp_duration,
        k.C_KPSTART: c.kp_ramp_start_time, k.C_KPFINAL: c.kp_before_ramp == 'final'}
    for i, value in values.items():
        v[i] = float(value)
    return v


def _reason(c, dt, s3, damped, scaled):
    """Return the WARN reasons of a good step, as pipeline.StepPipeline.step words them."""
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


_NO_NORMS = np.zeros(0)
_NO_NORMS.flags.writeable = False


class CompiledStepResult(StepResult):
    """
    The StepResult of a compiled step: its fields are read from the kernel's output vector.

    One output vector (kernels.out_layout) per step holds every figure; a
    field becomes an array view or a Python value when it is read (qdot at
    once), so a step builds no object its caller does not ask for.  The
    vector is the step's own (the next step writes a new one), so a result
    kept for later reads the same values, as the reference's does.
    """

    __slots__ = ('_out', '_k', '_config')
    ok = True

    def __init__(self, out, kernel, config):
        """Keep the output vector, the kernel (its layout) and the step's config."""
        self._out, self._k, self._config = out, kernel, config
        self.qdot = out[kernel.o_q:kernel.o_J]

    @property
    def reason(self):
        """Return the WARN reasons ('' when OK)."""
        o, h = self._out, self._k.head
        return _reason(self._config, o.item(h + _O_DT), o.item(_I_S3), o.item(_I_DAMPED),
                       o.item(_I_SCALED))

    @property
    def status(self):
        """Return WARN or OK."""
        return Level.WARN if self.reason else Level.OK

    @property
    def jacobian(self):
        """Return J_hat (p, m) of the step."""
        k = self._k
        return self._out[k.o_J:k.o_dx].reshape(k.p, k.m)

    @property
    def tracking_error(self):
        """Return x - x_d (p,)."""
        return self._out[self._k.o_dx:self._k.o_eh]

    @property
    def estimated_errors(self):
        """Return x - x_hat_l (L, p)."""
        k = self._k
        return self._out[k.o_eh:k.o_pots].reshape(k.L, k.p)

    @property
    def kp(self):
        """Return the step's k_p."""
        return self._out.item(self._k.head + _O_KP)

    @property
    def potentials(self):
        """Return the L + 1 potentials of the step."""
        return self._out[self._k.o_pots:self._k.o_xh]

    @property
    def cond(self):
        """Return sigma_max / sigma_min of J_hat."""
        s3 = self._out.item(_I_S3)
        return self._out.item(_I_S1) / s3 if s3 > 0.0 else math.inf

    @property
    def damped(self):
        """Return whether the pseudo-inverse was damped."""
        return self._out.item(_I_DAMPED) != 0.0

    @property
    def velocity_scaled(self):
        """Return whether the command was scaled to max_joint_velocity."""
        return self._out.item(_I_SCALED) != 0.0

    @property
    def weight_norms(self):
        """Return the norms of the weights that produced the command (before the update)."""
        k = self._k
        return self._out[k.o_n:k.size] if k.N else _NO_NORMS

    @property
    def learning_applied(self):
        """Return whether the update was committed."""
        return self._out.item(_I_LEARNED) != 0.0


_I_S1, _I_S3, _I_DAMPED, _I_SCALED, _I_LEARNED = 1, 3, 4, 5, 6   # kernels.I_*
_O_KP, _O_DT, _O_T, _O_LEARN = range(4)                           # kernels.O_*


class Kernel:
    """
    Common part of the compiled steps: the config vector, the output layout, warm-up timing.

    A step (:meth:`step`) allocates one output vector, writes dt, t and the
    learning switch into it, calls the kernel's ``*_entry_arrays`` once on
    the five input vectors as given (any float64 1-D arrays: C order,
    strided or read-only; the kernel checks their lengths and packs them),
    and wraps the vector in a :class:`CompiledStepResult`.  Inputs of
    another type (lists, other dtypes) do not match its compiled signature
    (numba raises TypeError: compiling at a step is disabled); they are
    converted by :meth:`inputs` and go to the ``*_entry`` on the packed
    vector, as before.
    """

    def __init__(self, ctrl, L=0, N=0):
        """Keep the controller, the output layout and the sizes; warm up (compile or load)."""
        from dlc_ros.core import kernels
        self.k = kernels
        self.ctrl = ctrl
        self.m, self.p = ctrl.num_joints, ctrl.task_dim
        self.L, self.N = L, N
        (self.head, self.o_q, self.o_J, self.o_dx, self.o_eh, self.o_pots, self.o_xh,
         self.o_n, self.size) = kernels.out_layout(self.m, self.p, L, N)
        self._o_dt, self._o_t, self._o_learn = (self.head + _O_DT, self.head + _O_T,
                                                self.head + _O_LEARN)
        self._inp_len = 2 * self.m + 3 * self.p
        self._m_shape = (self.m,)
        self._cfg_of, self._cfg = None, None
        #: Steps asked of the kernel, and those it handed back to the numpy step.
        self.calls = self.fallbacks = 0
        #: Steps whose inputs were converted first (not float64 arrays).
        self.converted = 0
        t0 = time.perf_counter()
        self.warm_up()
        self.warm_up_seconds = time.perf_counter() - t0

    def cfg(self):
        """Return the config vector of the controller's current config (rebuilt on change)."""
        c = self.ctrl.config
        if c is not self._cfg_of:
            self._cfg_of, self._cfg = c, config_vector(c)
        return self._cfg

    def warm_up(self):
        """Call the kernel once with this controller's types (compiles or loads the cache)."""
        raise NotImplementedError

    def _warm_out(self, learning=0.0):
        out = np.zeros(self.size)
        out[self._o_dt], out[self._o_learn] = 0.002, learning
        return out

    @staticmethod
    def _compile_arrays(entry, tail):
        """
        Compile ``entry`` for any five float64 1-D input arrays and ``tail``; disable compiling.

        The inputs are typed read-only, any layout, so that every float64
        vector converts to them (numba keeps that conversion); with
        compiling disabled, another type raises TypeError instead of
        compiling at a step.
        """
        from numba import types
        vec = types.Array(types.float64, 1, 'A', readonly=True)
        entry.disable_compile(False)
        try:
            entry.compile((vec,) * 5 + tuple(tail))
        finally:
            entry.disable_compile(True)

    def _fallback(self, q, qdot, x, x_d, xdot_d, dt, t):
        """Count a step handed to the numpy step, and run it."""
        self.fallbacks += 1
        return self.ctrl.reference_step(q, qdot, x, x_d, xdot_d, dt, t)

    def new_out(self, dt, t, learning):
        """Return a new output vector with dt, t and the learning switch, or None: not floats."""
        out = np.empty(self.size)
        try:
            out[self._o_dt] = dt
            out[self._o_t] = t
        except (TypeError, ValueError):
            return None
        out[self._o_learn] = learning
        return out

    def inputs(self, q, qdot, x, x_d, xdot_d):
        """
        Return (q, qdot, x, x_d, xdot_d) as one new float64 array, or None.

        The shapes step_inputs accepts unchanged ((m,), (p,) sequences);
        anything it would reshape or refuse (None) goes to the numpy step.
        """
        m, p = self.m, self.p
        self.converted += 1
        try:
            inp = np.concatenate((q, qdot, x, x_d, xdot_d), dtype=np.float64)
            if (len(inp) != self._inp_len or len(q) != m or len(qdot) != m
                    or len(x) != p or len(x_d) != p or inp.ndim != 1):
                return None
        except (TypeError, ValueError):
            return None
        return inp


class OracleKernel(Kernel):
    """A0's step (KnownJacobianController) in kernels.oracle_entry_arrays."""

    def warm_up(self):
        """Compile (or load) oracle_entry and oracle_entry_arrays; call them on a zero state."""
        from numba import typeof, types
        self._J_shape = (self.p, self.m)
        J, cfg, out = np.eye(self.p, self.m), self.cfg(), self._warm_out()
        mat = types.Array(types.float64, 2, 'A', readonly=True)
        self._compile_arrays(self.k.oracle_entry_arrays, (mat, typeof(cfg), typeof(out)))
        z = np.zeros(self.m), np.zeros(self.m), np.zeros(self.p), np.zeros(self.p), \
            np.zeros(self.p)
        self.k.oracle_entry_arrays(*z, J, cfg, out)
        self.k.oracle_entry(np.zeros(self._inp_len), J, cfg, self._warm_out())

    def step(self, q, qdot, x, x_d, xdot_d, dt, t):
        """Return A0's StepResult (ctrl.step; the numpy step where the kernel cannot finish)."""
        ctrl = self.ctrl
        self.calls += 1
        out = np.empty(self.size)
        try:
            out[self._o_dt] = dt
            out[self._o_t] = t
            # what step_inputs makes of q, for jacobian_fn
            if type(q) is not np.ndarray or q.dtype is not _F64 or q.shape != self._m_shape:
                q = as_vector(q, self.m)
        except (TypeError, ValueError):
            return self._fallback(q, qdot, x, x_d, xdot_d, dt, t)
        if ctrl.fault:
            return self._fallback(q, qdot, x, x_d, xdot_d, dt, t)
        out[self._o_learn] = 0.0
        c = ctrl.config
        cfg = self._cfg if c is self._cfg_of else self.cfg()
        J = ctrl.jacobian_fn(q)
        try:
            self.k.oracle_entry_arrays(q, qdot, x, x_d, xdot_d, J, cfg, out)
        except TypeError:                 # not float64 arrays: convert, as the reference
            inp = self.inputs(q, qdot, x, x_d, xdot_d)
            if inp is None:
                return self._fallback(q, qdot, x, x_d, xdot_d, dt, t)
            # KnownJacobianController.jacobian, its conversions only where needed
            if type(J) is not np.ndarray or J.dtype != np.float64 or J.shape != self._J_shape:
                J = np.asarray(J, dtype=float).reshape(self._J_shape)
            flags = J.flags
            if not (flags.c_contiguous and flags.writeable):
                J = np.array(J, order='C')
            self.k.oracle_entry(inp, J, cfg, out)
        if out[0]:                        # kernels.I_CODE: FALLBACK
            return self._fallback(q, qdot, x, x_d, xdot_d, dt, t)
        res = _OracleResult(out, self, c)
        res.jacobian = J
        return res

    def probe(self, q, qdot, x, x_d, xdot_d, dt, t):
        """Return (entry, args): the kernel call a step makes, on a fresh output (benchmarks)."""
        return self.k.oracle_entry_arrays, (q, qdot, x, x_d, xdot_d,
                                            self.ctrl.jacobian_fn(q), self.cfg(),
                                            self.new_out(dt, t, 0.0))


class _OracleResult(CompiledStepResult):
    """A0's result: the true J given to the step, no modules, no weights."""

    __slots__ = ('jacobian',)
    estimated_errors = property(lambda self: self._k.ctrl._no_errors,
                                doc='Return the (0, p) errors of no module.')


class DeepKernel(Kernel):
    """
    The deep controller's step (DeepJacobianController) in kernels.deep_entry.

    The kernel works on arrays of its own: two sets of weight arrays (the
    current ones, read, and the next ones, written; swapped on a step that
    learned, so no copy), the norms and the observers (updated in place):
    on the first step (and after anything else set the network's arrays or
    ``x_hat``, e.g. load, set_parameters or a numpy step that learned) it
    copies them into new arrays and gives those to the controller
    (``parameters()``, ``x_hat``: the steps that follow write into them
    again; copy them to keep a value).  Arrays handed in by a caller are
    never written.
    """

    def __init__(self, ctrl):
        """Allocate the scratch arrays of the new weights; warm up."""
        net = ctrl.network
        self.n = net.num_layers
        self._W = self._Wo = None         # the arrays this kernel owns (set on a step)
        self._newW = tuple([np.empty(w.shape) for w in net.W])
        self._newWo = tuple([np.empty(w.shape) for w in net.Wo])
        self._norms = np.ones(self.n + net.num_modules)
        self._x_hat = None
        super().__init__(ctrl, net.num_modules, self.n + net.num_modules)

    def warm_up(self):
        """Compile (or load) deep_entry and deep_entry_arrays; call them on weight copies."""
        from numba import typeof
        net = self.ctrl.network
        W = tuple([np.array(w, dtype=np.float64, order='C') for w in net.W])
        Wo = tuple([np.array(w, dtype=np.float64, order='C') for w in net.Wo])
        state = (self._newW, self._newWo, np.ones(self.N), np.zeros((self.L, self.p)),
                 self.cfg())
        out = self._warm_out(1.0)
        self._compile_arrays(self.k.deep_entry_arrays,
                             [typeof(a) for a in (W, Wo) + state + (out,)])
        z = np.zeros(self.m), np.zeros(self.m), np.zeros(self.p), np.zeros(self.p), \
            np.zeros(self.p)
        self.k.deep_entry_arrays(*z, W, Wo, *state, out)
        self.k.deep_entry(np.zeros(self._inp_len), W, Wo, *state, self._warm_out(1.0))

    def _own(self):
        """Copy the controller's weights and observers into this kernel's arrays."""
        ctrl = self.ctrl
        net = ctrl.network
        if len(net.W) != self.n or len(net.Wo) != self.L:
            return False
        params = net.W + net.Wo
        norms = ctrl._norms(params)       # the reference's figures (cached per array)
        copies = [np.array(a, dtype=np.float64, order='C') for a in params]
        if any(a.shape != b.shape for a, b in zip(copies, self._newW + self._newWo)):
            return False
        self._norms[:] = norms
        ctrl.set_parameters(copies)
        # the numpy step's norm cache reads this kernel's norms, kept current in place
        ctrl._norm_arrays, ctrl._norm_values = tuple(copies), self._norms
        self._W, self._Wo = tuple(copies[:self.n]), tuple(copies[self.n:])
        return True

    def step(self, q, qdot, x, x_d, xdot_d, dt, t):
        """Return the deep controller's StepResult (ctrl.step; numpy where the kernel cannot)."""
        ctrl = self.ctrl
        self.calls += 1
        out = np.empty(self.size)
        try:
            out[self._o_dt] = dt
            out[self._o_t] = t
        except (TypeError, ValueError):
            return self._fallback(q, qdot, x, x_d, xdot_d, dt, t)
        if ctrl.fault or not ctrl._observers_ready:
            return self._fallback(q, qdot, x, x_d, xdot_d, dt, t)
        out[self._o_learn] = 1.0 if ctrl.learning_enabled else 0.0
        net = ctrl.network
        W, Wo = self._W, self._Wo
        if (W is None or not all(map(is_, net.W, W)) or not all(map(is_, net.Wo, Wo))
                or len(net.W) != self.n or len(net.Wo) != self.L
                or ctrl._norm_values is not self._norms):
            if not self._own():
                return self._fallback(q, qdot, x, x_d, xdot_d, dt, t)
            W, Wo = self._W, self._Wo
        x_hat = ctrl.x_hat
        if x_hat is not self._x_hat:
            x_hat = self._x_hat = ctrl.x_hat = np.array(x_hat, dtype=np.float64, order='C')
        c = ctrl.config
        cfg = self._cfg if c is self._cfg_of else self.cfg()
        try:
            self.k.deep_entry_arrays(q, qdot, x, x_d, xdot_d, W, Wo, self._newW, self._newWo,
                                     self._norms, x_hat, cfg, out)
        except TypeError:                 # not float64 arrays: convert, as the reference
            inp = self.inputs(q, qdot, x, x_d, xdot_d)
            if inp is None:
                return self._fallback(q, qdot, x, x_d, xdot_d, dt, t)
            self.k.deep_entry(inp, W, Wo, self._newW, self._newWo, self._norms, x_hat, cfg,
                              out)
        if out[0]:                        # kernels.I_CODE: FALLBACK, nothing committed
            return self._fallback(q, qdot, x, x_d, xdot_d, dt, t)
        if out[_I_LEARNED]:               # the new weights are in the other set: swap
            self._W, self._newW = self._newW, W
            self._Wo, self._newWo = self._newWo, Wo
            net.W, net.Wo = list(self._W), list(self._Wo)
            ctrl._norm_arrays = self._W + self._Wo
        return CompiledStepResult(out, self, c)

    def probe(self, q, qdot, x, x_d, xdot_d, dt, t):
        """
        Return (entry, args): the kernel call a step makes, on copies of the state (benchmarks).

        The copies are the controller's current weights, norms and
        observers (the call commits into them, not into the controller).
        """
        ctrl = self.ctrl
        copies = [np.array(a, order='C') for a in ctrl.network.W + ctrl.network.Wo]
        return self.k.deep_entry_arrays, (
            q, qdot, x, x_d, xdot_d, tuple(copies[:self.n]), tuple(copies[self.n:]),
            self._newW, self._newWo, np.array(self._norms), np.array(ctrl.x_hat, order='C'),
            self.cfg(), self.new_out(dt, t, bool(ctrl.learning_enabled)))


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
