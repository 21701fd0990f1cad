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
it is kept short: a few identity checks that the kernel's state vector is
the controller's, one call (kernels.deep_entry_arrays /
oracle_entry_arrays on the inputs as given, dt, t and that state vector:
k_p, the input gate, the step and, for the deep controller, its commit in
place, see :class:`DeepKernel`) that writes the output vector of a reused
result (:class:`Kernel`), whose fields (:class:`CompiledStepResult`) are
read from that vector when they are asked for; inputs of another type are
converted (:meth:`Kernel.inputs`; whatever step_inputs would reshape goes
to numpy).
A step the kernel cannot finish as the pipeline would (an ERROR, a
latched fault, the closed-form pseudo-inverse handing over to the SVD, eqP1
with m > 3) comes back FELL_BACK from the kernel, having committed
nothing, and :meth:`StepPipeline.reference_step` (the numpy step) runs
instead, so every error message and latch is the reference's.
"""

import math
import sys
import time

import numpy as np

from dlc_ros.contract import Level
from dlc_ros.core.config import ConfigError, ControllerConfig, CORE_KERNELS
from dlc_ros.core.pipeline import StepResult
from dlc_ros.core.safety import as_vector

_F64 = np.dtype(np.float64)
_ndarray = np.ndarray
_new = object.__new__
_rc = sys.getrefcount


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
        k.C_KPSTART: c.kp_ramp_start_time, k.C_KPFINAL: c.kp_before_ramp == 'final',
        k.C_TS: c.control_period, k.C_LSEXP: c.learning_step_exponent}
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

    One output vector (kernels.out_layout) per result holds every figure
    of its step; a field becomes an array view or a Python value when it is
    read (qdot is a view made once), so a step builds no object its caller
    does not ask for.  A kernel reuses its results (:class:`Kernel`), but
    never one that is referenced outside it: a result kept for later, or
    any array read from it, keeps its values, as the reference's does.
    """

    __slots__ = ('_out', '_k', '_config')
    ok = True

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
_LEARNED = 2                                                      # kernels.LEARNED
_RING = 4          # results (and output vectors) a kernel reuses in turn; a power of 2


class Kernel:
    """
    Common part of the compiled steps: the state vector, the results, warm-up timing.

    A step (:meth:`step`) checks that the kernel's state is the
    controller's (config, weights, observers: else :meth:`_prepare` makes it
    so, or hands the step to numpy), takes a free result from its ring,
    calls the kernel's ``*_entry_arrays`` once on the five input vectors as
    given (any float64 1-D arrays: C order, strided or read-only; the kernel
    checks their lengths and packs them), dt, t (and the learning switch)
    and the state vector, which writes the result's output vector, and
    returns the result.  Inputs of another type (lists, other dtypes) do not
    match its compiled signature (numba raises TypeError: compiling at a
    step is disabled); they are converted by :meth:`inputs` and go to the
    ``*_entry`` on the packed vector, as before.

    The results are reused, so that a step allocates nothing: the kernel
    keeps a ring of _RING results, each with its own output vector, and a
    step takes the next one that nobody else references (sys.getrefcount of
    the result, its output vector and its qdot view: a caller keeping the
    result, or any array of it, keeps its values), else a new one.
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
        self._inp_len = 2 * self.m + 3 * self.p
        self._m_shape = (self.m,)
        self._cfg_of = None
        #: Steps asked of the kernel, and those it handed back to the numpy step.
        self.calls = self.fallbacks = 0
        #: Steps whose inputs were converted first (not float64 arrays).
        self.converted = 0
        self._ring = [self._new_result() for _ in range(_RING)]
        self._next = 0
        res = self._ring[0]               # counted as _claim counts: one local reference
        self._free = _rc(res) + _rc(res._out) + _rc(res.qdot)
        t0 = time.perf_counter()
        self.warm_up()
        self.warm_up_seconds = time.perf_counter() - t0

    def _set_config(self, c):
        """Write the config vector of ControllerConfig c into the state vector."""
        self._state[:self.k.CONFIG_SIZE] = config_vector(c)
        self._cfg_of = c

    def warm_up(self):
        """Call the kernel once with this controller's types (compiles or loads the cache)."""
        raise NotImplementedError

    def _new_result(self):
        res = _new(self._result_type)
        out = np.zeros(self.size)
        res._out, res._k, res._config, res.qdot = out, self, None, out[self.o_q:self.o_J]
        return res

    def _claim(self):
        """Return the next result of the ring if nobody else references it, else _scan's."""
        i = self._next
        res = self._ring[i]
        if _rc(res) + _rc(res._out) + _rc(res.qdot) == self._free:
            self._next = (i + 1) & (_RING - 1)
            return res
        return self._scan()

    def _scan(self):
        """Return a result of the ring nobody else references, or a new one in the ring."""
        ring, free = self._ring, self._free
        for i in range(_RING):
            res = ring[i]
            if _rc(res) + _rc(res._out) + _rc(res.qdot) == free:
                self._next = (i + 1) & (_RING - 1)
                return res
        i = self._next
        res = ring[i] = self._new_result()
        self._next = (i + 1) & (_RING - 1)
        return res

    @staticmethod
    def _compile_arrays(entry, inputs, tail):
        """
        Compile ``entry`` for ``inputs`` (types) then ``tail``; disable compiling.

        The vectors are typed read-only, any layout, so that every float64
        vector converts to them (numba keeps that conversion); with
        compiling disabled, another type raises TypeError instead of
        compiling at a step.
        """
        entry.disable_compile(False)
        try:
            entry.compile(tuple(inputs) + tuple(tail))
        finally:
            entry.disable_compile(True)

    @staticmethod
    def _vector_types():
        from numba import types
        return (types.Array(types.float64, 1, 'A', readonly=True),) * 5

    def _fallback(self, q, qdot, x, x_d, xdot_d, dt, t):
        """Count a step handed to the numpy step, and run it."""
        self.fallbacks += 1
        return self.ctrl.reference_step(q, qdot, x, x_d, xdot_d, dt, t)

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

    @staticmethod
    def _floats(dt, t):
        """Return (float(dt), float(t)) as step_inputs makes them, or None."""
        try:
            return float(dt), float(t)
        except (TypeError, ValueError):
            return None


class _OracleResult(CompiledStepResult):
    """A0's result: the true J given to the step, no modules, no weights."""

    __slots__ = ('jacobian',)
    estimated_errors = property(lambda self: self._k.ctrl._no_errors,
                                doc='Return the (0, p) errors of no module.')


class OracleKernel(Kernel):
    """A0's step (KnownJacobianController) in kernels.oracle_entry_arrays."""

    _result_type = _OracleResult

    def __init__(self, ctrl):
        """Allocate the state vector (config and scratch); warm up."""
        from dlc_ros.core import kernels
        self._state = np.zeros(kernels.oracle_state_size(ctrl.num_joints, ctrl.task_dim))
        super().__init__(ctrl)

    def _new_result(self):
        res = super()._new_result()
        res.jacobian = None
        return res

    def warm_up(self):
        """Compile (or load) oracle_entry and oracle_entry_arrays; call them on a zero state."""
        from numba import typeof, types
        self._J_shape = (self.p, self.m)
        self._set_config(self.ctrl.config)
        J, st, out = np.eye(self.p, self.m), self._state.copy(), np.zeros(self.size)
        mat = types.Array(types.float64, 2, 'A', readonly=True)
        self._compile_arrays(self.k.oracle_entry_arrays, self._vector_types(),
                             (mat, types.float64, types.float64, typeof(st), typeof(out)))
        z = np.zeros(self.m), np.zeros(self.m), np.zeros(self.p), np.zeros(self.p), \
            np.zeros(self.p)
        self.k.oracle_entry_arrays(*z, J, 0.002, 0.0, st, out)
        self.k.oracle_entry(np.zeros(self._inp_len), J, 0.002, 0.0, st, out)
        self._entry = self.k.oracle_entry_arrays

    def step(self, q, qdot, x, x_d, xdot_d, dt, t):
        """Return A0's StepResult (ctrl.step; the numpy step where the kernel cannot finish)."""
        ctrl = self.ctrl
        c = ctrl.config
        # q as step_inputs makes it, for jacobian_fn; anything else takes the slow path
        if (ctrl.fault or c is not self._cfg_of or type(q) is not _ndarray
                or q.dtype is not _F64 or q.shape != self._m_shape):
            return self._slow_step(q, qdot, x, x_d, xdot_d, dt, t)
        self.calls += 1
        res = self._claim()
        J = ctrl.jacobian_fn(q)
        try:
            code = self._entry(q, qdot, x, x_d, xdot_d, J, dt, t, self._state, res._out)
        except TypeError:                 # not float64 arrays: convert, as the reference
            return self._converted(res, c, q, qdot, x, x_d, xdot_d, J, dt, t)
        if not code:                      # kernels.FELL_BACK
            return self._fallback(q, qdot, x, x_d, xdot_d, dt, t)
        res._config = c
        res.jacobian = J
        return res

    def _slow_step(self, q, qdot, x, x_d, xdot_d, dt, t):
        """Bring the config vector up to date and convert q, then step; or run numpy."""
        ctrl = self.ctrl
        if ctrl.fault:
            self.calls += 1
            return self._fallback(q, qdot, x, x_d, xdot_d, dt, t)
        if ctrl.config is not self._cfg_of:
            self._set_config(ctrl.config)
        try:
            q = as_vector(q, self.m)
        except (TypeError, ValueError):
            self.calls += 1
            return self._fallback(q, qdot, x, x_d, xdot_d, dt, t)
        return self.step(q, qdot, x, x_d, xdot_d, dt, t)

    def _converted(self, res, c, q, qdot, x, x_d, xdot_d, J, dt, t):
        """Step on inputs converted as the reference does (TypeError of the arrays entry)."""
        floats = self._floats(dt, t)
        inp = self.inputs(q, qdot, x, x_d, xdot_d)
        if inp is None or floats is None:
            return self._fallback(q, qdot, x, x_d, xdot_d, dt, t)
        # KnownJacobianController.jacobian, its conversions only where needed
        if type(J) is not np.ndarray or J.dtype != np.float64 or J.shape != self._J_shape:
            J = np.asarray(J, dtype=float).reshape(self._J_shape)
        flags = J.flags
        if not (flags.c_contiguous and flags.writeable):
            J = np.array(J, order='C')
        if not self.k.oracle_entry(inp, J, floats[0], floats[1], self._state, res._out):
            return self._fallback(q, qdot, x, x_d, xdot_d, dt, t)
        res._config = c
        res.jacobian = J
        return res

    def probe(self, q, qdot, x, x_d, xdot_d, dt, t):
        """Return (entry, args): the kernel call a step makes, on a fresh output (benchmarks)."""
        return self._entry, (q, qdot, x, x_d, xdot_d, self.ctrl.jacobian_fn(q), dt, t,
                             self._state.copy(), np.zeros(self.size))


class DeepKernel(Kernel):
    """
    The deep controller's step (DeepJacobianController) in kernels.deep_entry_arrays.

    The kernel works on one state vector of its own (kernels.state_vector):
    the config vector, the norms, the observers and two sets of weight
    arrays, the current one (read) and the next one (written; it becomes
    the current one on a step that learned, so no copy).  The controller's
    weights (``network.W``, ``network.Wo``, ``parameters()``), their norms
    and ``x_hat`` are views of it: on the first step, and after anything
    else set them (load, set_parameters, a numpy step that learned), the
    step copies the controller's arrays into the current set and gives the
    views to the controller, so the steps that follow write into them again
    (copy them to keep a value).  Arrays handed in by a caller are never
    written.
    """

    _result_type = CompiledStepResult

    def __init__(self, ctrl):
        """Allocate the state vector and its views; warm up."""
        from dlc_ros.core import kernels
        net = ctrl.network
        self.n = net.num_layers
        L = net.num_modules
        shapes = [w.shape for w in net.W] + [w.shape for w in net.Wo]
        self._state = st = kernels.state_vector(shapes, L, ctrl.num_joints, ctrl.task_dim)
        N = len(shapes)
        o = int(st[kernels.S_NORMS])
        self._norms = st[o:o + N]
        o = int(st[kernels.S_XHAT])
        self._x_hat = st[o:o + L * ctrl.task_dim].reshape(L, ctrl.task_dim)
        self._sets = []
        for k in (0, 1):
            base = int(st[kernels.S_SET0]) + k * int(st[kernels.S_SET])
            views = []
            for i, shape in enumerate(shapes):
                off = base + int(st[kernels.S_ARRAYS + 4 * i])
                views.append(st[off:off + int(np.prod(shape))].reshape(shape))
            # (W, Wo as the private lists compared with the network's, all as a tuple)
            self._sets.append((views[:self.n], views[self.n:], tuple(views)))
        self._W = self._Wo = None         # the current set's lists, once the kernel owns them
        self._cur = 0                     # the current set (kernels.S_CUR, flipped with it)
        super().__init__(ctrl, L, N)

    def warm_up(self):
        """Compile (or load) deep_entry and deep_entry_arrays; call them on a state copy."""
        from numba import typeof, types
        self._set_config(self.ctrl.config)
        st, out = self._state.copy(), np.zeros(self.size)
        self._compile_arrays(self.k.deep_entry_arrays, self._vector_types(),
                             (types.float64, types.float64, types.boolean, typeof(st),
                              typeof(out)))
        z = np.zeros(self.m), np.zeros(self.m), np.zeros(self.p), np.zeros(self.p), \
            np.zeros(self.p)
        self.k.deep_entry_arrays(*z, 0.002, 0.0, True, st, out)
        self.k.deep_entry(np.zeros(self._inp_len), 0.002, 0.0, True, st, out)
        self._entry = self.k.deep_entry_arrays

    def _own(self):
        """Copy the controller's weights into the current set; give the controller its views."""
        ctrl = self.ctrl
        net = ctrl.network
        if len(net.W) != self.n or len(net.Wo) != self.L:
            return False
        params = net.W + net.Wo
        W, Wo, views = self._sets[self._cur]
        if any(np.shape(a) != v.shape for a, v in zip(params, views)):
            return False
        norms = ctrl._norms(params)       # the reference's figures (cached per array)
        # copies first: some of the arrays may be views of this state (e.g. of the other set)
        sources = [np.array(a, dtype=np.float64) for a in params]
        for v, a in zip(views, sources):
            v[...] = a
        self._norms[:] = norms
        ctrl.set_parameters(list(views))
        # the numpy step's norm cache reads this kernel's norms, kept current in place
        ctrl._norm_arrays, ctrl._norm_values = views, self._norms
        self._W, self._Wo = W, Wo
        return True

    def step(self, q, qdot, x, x_d, xdot_d, dt, t):
        """Return the deep controller's StepResult (ctrl.step; numpy where the kernel cannot)."""
        ctrl = self.ctrl
        c = ctrl.config
        if (not self._owns(ctrl.network) or ctrl.fault or not ctrl._observers_ready
                or c is not self._cfg_of or ctrl.x_hat is not self._x_hat):
            return self._slow_step(q, qdot, x, x_d, xdot_d, dt, t)
        self.calls += 1
        res = self._claim()
        try:
            code = self._entry(q, qdot, x, x_d, xdot_d, dt, t,
                               True if ctrl.learning_enabled else False, self._state, res._out)
        except TypeError:                 # not float64 arrays: convert, as the reference
            return self._converted(res, c, q, qdot, x, x_d, xdot_d, dt, t)
        if code == _LEARNED:
            self._swap_sets()
        elif not code:                    # kernels.FELL_BACK: nothing committed
            return self._fallback(q, qdot, x, x_d, xdot_d, dt, t)
        res._config = c
        return res

    def _owns(self, net):
        """Return whether the network's weight lists hold this kernel's current views."""
        try:
            return net.W == self._W and net.Wo == self._Wo
        except (TypeError, ValueError):   # another array: numpy's == of two arrays
            return False

    def _swap_sets(self):
        """Make the set the kernel just wrote current (a step that learned): swap the views."""
        self._cur = cur = 1 - self._cur
        self._W, self._Wo, views = self._sets[cur]
        net = self.ctrl.network
        net.W[:] = self._W                # in the network's own lists: no new list
        net.Wo[:] = self._Wo
        self.ctrl._norm_arrays, self.ctrl._norm_values = views, self._norms

    def _slow_step(self, q, qdot, x, x_d, xdot_d, dt, t):
        """Make the state vector the controller's (weights, observers, config), then step."""
        ctrl = self.ctrl
        if ctrl.fault or not ctrl._observers_ready:
            self.calls += 1
            return self._fallback(q, qdot, x, x_d, xdot_d, dt, t)
        net = ctrl.network
        if not self._owns(net) and not self._own():
            self.calls += 1
            return self._fallback(q, qdot, x, x_d, xdot_d, dt, t)
        if ctrl.x_hat is not self._x_hat:
            if np.shape(ctrl.x_hat) != self._x_hat.shape:
                self.calls += 1
                return self._fallback(q, qdot, x, x_d, xdot_d, dt, t)
            self._x_hat[...] = ctrl.x_hat
            ctrl.x_hat = self._x_hat
        if ctrl.config is not self._cfg_of:
            self._set_config(ctrl.config)
        return self.step(q, qdot, x, x_d, xdot_d, dt, t)

    def _converted(self, res, c, q, qdot, x, x_d, xdot_d, dt, t):
        """Step on inputs converted as the reference does (TypeError of the arrays entry)."""
        floats = self._floats(dt, t)
        inp = self.inputs(q, qdot, x, x_d, xdot_d)
        if inp is None or floats is None:
            return self._fallback(q, qdot, x, x_d, xdot_d, dt, t)
        ctrl = self.ctrl
        code = self.k.deep_entry(inp, floats[0], floats[1],
                                 True if ctrl.learning_enabled else False, self._state,
                                 res._out)
        if code == _LEARNED:
            self._swap_sets()
        elif not code:
            return self._fallback(q, qdot, x, x_d, xdot_d, dt, t)
        res._config = c
        return res

    def probe(self, q, qdot, x, x_d, xdot_d, dt, t):
        """
        Return (entry, args): the kernel call a step makes, on a copy of the state (benchmarks).

        The copy has the controller's current weights, norms and observers
        (the call commits into it, not into the controller).
        """
        return self._entry, (q, qdot, x, x_d, xdot_d, dt, t, bool(self.ctrl.learning_enabled),
                             self._state.copy(), np.zeros(self.size))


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
