"""
Settings of the deep-Jacobian controller: one table, one dataclass made from it.

PARAMETER_SPECS is the single source of truth: the controller node declares
its ROS parameters from it (type, description with units, range, read_only,
choices), ControllerConfig's fields and defaults are generated from it, and
ControllerConfig.validate() checks the same ranges (ParamSpec.problem) plus
the cross-parameter rules of the paper (a <= b, a_l <= b_l, positive gains).
Defaults are the paper's Section 4 region-control settings; every default is
written once, in the table.

Learning-rate interpretation (``eta_mode``): the paper states eta = 0.01
next to continuous-time laws dW/dt = alpha f(W) (eq9-eq261) without saying
how eta enters.  ``per_step`` (default) reads it as the discrete rule
W <- W + eta alpha f(W) applied once per control period T_s
(``control_period``), implemented as W += dt (eta / T_s) alpha f so that
jitter in dt is handled (effective continuous gain alpha eta / T_s, 5 alpha at
the defaults).  ``per_second`` reads eta as a plain multiplier of the
continuous laws: W += dt eta alpha f.
"""

import dataclasses

from dlc_ros.contract import PARAM_TYPES, ParamSpec
from dlc_ros.core.update_laws import WEIGHT_STEPS

VARIANTS = ('region', 'tracking')
ETA_MODES = ('per_step', 'per_second')
#: Values of ``core_kernel`` (dlc_ros.core.compiled_step).
CORE_KERNELS = ('auto', 'numpy', 'numba')
KP_BEFORE_RAMP = ('final', 'initial')


class ConfigError(ValueError):
    """A setting is out of range or inconsistent; the message names it."""


def _p(name, type_, default, description, lo=None, hi=None, read_only=False, choices=()):
    return ParamSpec(name, type_, default, description, lo, hi, read_only, tuple(choices))


PARAMETER_SPECS = (
    _p('variant', 'string', 'region',
       'region: eq1/eq9/eq10/eq25/eq261 with control law eq16; '
       'tracking: eq1a/eq9a/eq10a/eq25a/eq261a with eq16a', choices=VARIANTS),
    _p('hidden_sizes', 'integer_array', (24, 24, 24),
       'hidden layer widths h_1..h_{n-1} of each column network (paper 24, 24, 24: '
       'n = 4, two estimated-error modules)', 1, 1024, read_only=True),
    _p('activation', 'string', 'sigmoid', 'hidden activation sigma',
       read_only=True, choices=('sigmoid', 'tanh')),
    _p('init_seed', 'integer', 0, 'seed of the random weight initialisation', 0, 2 ** 31 - 1,
       read_only=True),
    _p('init_scale', 'double', 1.0,
       'initial weights ~ N(0, (init_scale / sqrt(fan_in))^2), dimensionless', 1e-6, 100.0,
       read_only=True),
    _p('learning_enabled', 'bool', True,
       'apply the update laws each step (false: weights frozen, observers still run)'),
    _p('estimated_error_learning', 'bool', True,
       'update the estimated-error modules (W_1..W_{n-2}, Wo_l) with eq9/eq10; '
       'false: only the tracking-error layers learn'),
    _p('eta', 'double', 0.01, 'learning rate eta multiplying every alpha (see eta_mode), '
       'dimensionless', 0.0, 1000.0),
    _p('eta_mode', 'string', 'per_step',
       'per_step: W += eta alpha f once per control period (rate eta/control_period); '
       'per_second: W += dt eta alpha f', choices=ETA_MODES),
    _p('control_period', 'double', 0.002,
       'nominal control period T_s used by eta_mode per_step, s', 1e-5, 1.0),
    _p('max_step_dt', 'double', 0.05,
       'longest dt integrated by the update laws; longer steps are clamped with a WARN, s',
       1e-5, 10.0),
    _p('weight_step', 'string', 'bounded',
       'discrete step of the update laws: bounded (exact leakage factor in (0, 1], '
       'normalised rate, |W+ - W| < step gain * weight_rate_limit; update_laws.bounded_step) '
       'or euler (explicit Euler, the leakage factor 1 - g alpha beta |e| can turn negative)',
       choices=WEIGHT_STEPS),
    _p('weight_rate_limit', 'double', 1.0,
       'nu of the bounded step: the rate alpha f(W) of a layer is divided by '
       '1 + alpha (|G| + beta |e| |W|) / nu, so its Frobenius norm stays below nu '
       '(per unit of learning time, see eta_mode)', 1e-9, 1e12),
    _p('learning_gain_limit', 'double', 0.0,
       'kappa of the bounded step (update_laws.bounded_step, eqB4): each layer\'s alpha is '
       'divided by 1 + g alpha r / kappa, g the step\'s learning time and r = |G|^2 / |e|^2 '
       'the layer\'s regressor energy, so the learning loop\'s gain per control step '
       'g alpha r stays below kappa whatever the step length, speed or alpha; 0: off '
       '(the paper\'s alpha), dimensionless', 0.0, 100.0),
    _p('learning_step_exponent', 'double', 0.0,
       'p of eqB6 (update_laws.step_length_factor): a step longer than control_period T_s '
       'learns for its learning time times (T_s / dt)^p, so the learning loop\'s gain per '
       'second falls with the step length as the boundary layer\'s gain (eqS2) does; a '
       'shorter step is not scaled up; 0: off (every step learns for its dt), '
       'dimensionless', 0.0, 4.0),
    _p('learning_error_limit', 'double', 0.0,
       'm: the errors that drive the update laws (eq9-eq261: E and each module\'s E_hat) are '
       'scaled down to this norm when larger (update_laws.limit_error), so a large but steady '
       'error (a tool grasped: 150 mm) does not drive the leakage and gradient with its full '
       'size and collapse J_hat; the control law still sees the whole error; 0: off (the '
       'paper\'s laws)', 0.0, 10.0),
    _p('alpha_module_input', 'double', 1.0, 'alpha_l of eq9 (module input weights)',
       0.0, 1e6),
    _p('alpha_module_output', 'double', 1.0, 'alpha^o_l of eq10 (module output heads)',
       0.0, 1e6),
    _p('alpha_tracking_input', 'double', 1.0, 'alpha_{n-1} of eq25', 0.0, 1e6),
    _p('alpha_tracking_output', 'double', 1.0, 'alpha_n of eq261', 0.0, 1e6),
    _p('beta_module_input', 'double', 1.0, 'beta_l of eq9 (leakage), 1/m', 0.0, 1e6),
    _p('beta_module_output', 'double', 1.0, 'beta^o_l of eq10 (leakage), 1/m', 0.0, 1e6),
    _p('beta_tracking_input', 'double', 1.0, 'beta_{n-1} of eq25 (leakage), 1/m', 0.0, 1e6),
    _p('beta_tracking_output', 'double', 1.0, 'beta_n of eq261 (leakage), 1/m', 0.0, 1e6),
    _p('kp_initial', 'double', 0.01,
       'k_0: k_p = k_pl at the start of a trajectory (Section 4 ramp), 1/s', 1e-9, 1e4),
    _p('kp_final', 'double', 10.0, 'k_T: k_p = k_pl after kp_ramp_duration, 1/s', 1e-9, 1e4),
    _p('kp_ramp_duration', 'double', 20.0,
       'T of the cubic k_p ramp from kp_initial to kp_final, s', 1e-6, 1e6),
    _p('kp_ramp_start_time', 'double', 0.0,
       'time on the trajectory clock at which the k_p ramp starts (k_p before it: '
       'kp_before_ramp); experiment --kp-ramp-start lemniscate sets it to the lemniscate '
       'start, s', 0.0, 1e6),
    _p('kp_before_ramp', 'string', 'final',
       'k_p = k_pl before kp_ramp_start_time (the moves to the first lap, which the paper '
       'does not have): final (kp_final, the working gain) or initial (kp_initial)',
       choices=KP_BEFORE_RAMP),
    _p('ks', 'double', 0.001, 'k_s of eq16/eq16a (saturation / sign term), m/s', 0.0, 10.0),
    _p('ksl', 'double', 0.001, 'k_sl of eq1/eq1a (observer saturation / sign term), m/s',
       0.0, 10.0),
    _p('robust_boundary_layer', 'double', 0.0,
       'phi_0: tracking control (eq16a) only: the robust term k_s sgn(dx), a relay that '
       'chatters, becomes k_s sat(dx) of eq19 with width phi = max(phi_0, c k_s dt) '
       '(eqS1, eqS2 in control_law.py; c: robust_layer_steps); the observers (eq1a) keep '
       'sgn; phi = 0: sgn (the paper), m', 0.0, 1.0),
    _p('robust_layer_steps', 'double', 0.0,
       'c of eqS2: the boundary layer is at least c k_s dt wide (the distance the robust '
       'term moves the error in c steps of dt), so its gain within the layer is at most '
       'pi / (2 c dt): a bounded loop gain per step at any pose rate; 0: phi = phi_0, '
       'dimensionless', 0.0, 1000.0),
    _p('region_bound', 'double', 0.001, 'b_i of eq17 for the tracking error, m', 1e-9, 10.0),
    _p('observer_bound', 'double', 0.001, 'b_li of eq17 for the estimated errors, m',
       1e-9, 10.0),
    _p('sat_width', 'double', 0.001, 'a_i of eq19 for the tracking error (<= region_bound), m',
       1e-9, 10.0),
    _p('observer_sat_width', 'double', 0.001,
       'a_li of eq19 for the estimated errors (<= observer_bound), m', 1e-9, 10.0),
    _p('region_exponent', 'integer', 2, 'N of eq17 and eq11 (integer >= 2)', 2, 10),
    _p('jacobian_sigma_floor', 'double', 0.0,
       'sigma_f: while sigma_min(J_hat(q)) < sigma_f the tracking layers also follow the '
       'gradient of sigma_min (eqP1 in controller.py), a barrier keeping J_hat away from '
       'rank loss; 0: off (the paper\'s laws), m/rad', 0.0, 10.0),
    _p('region_error_limit', 'double', 0.0,
       'xi_max: each axis of the region error Delta xi (eq17) of the control law and of '
       'eq25/eq261 is clipped to +-xi_max (the gradient of a potential that grows '
       'linearly beyond it, eqR1 in controller.py), so a few-cm error no longer gives a '
       'cubic command; 0: off (the paper\'s eq17), m', 0.0, 10.0),
    _p('damping_sigma_threshold', 'double', 0.02,
       'damped pseudo-inverse engages when the smallest singular value of J_hat is '
       'below this, m/rad', 1e-9, 10.0),
    _p('damping_max', 'double', 0.02,
       'lambda_max of the damped pseudo-inverse (reached at sigma_min = 0), m/rad',
       1e-9, 10.0),
    _p('max_joint_velocity', 'double', 1.0,
       'per-joint speed limit; the whole command vector is scaled to respect it (the '
       'controller node refuses values above the robot\'s joint speed limit), rad/s',
       1e-6, 100.0),
    _p('command_norm_limit', 'double', 50.0,
       'divergence guard: an unscaled command with a larger norm stops the controller '
       '(ERROR, latched), rad/s', 1e-6, 1e9),
    _p('weight_norm_limit', 'double', 1e4,
       'divergence guard: a weight layer with a larger Frobenius norm stops the '
       'controller (ERROR, latched, last good weights kept)', 1e-6, 1e12),
    _p('core_kernel', 'string', 'auto',
       'implementation of the core step: numpy (the reference), numba (the same step '
       'compiled, dlc_ros.core.kernels; refused when numba does not import) or auto '
       '(numba when it imports, else numpy); controllers without a compiled step '
       '(all but deep and A0) run numpy', read_only=True, choices=CORE_KERNELS),
)

_SPECS = {s.name: s for s in PARAMETER_SPECS}


class _ConfigMethods:
    """Methods of ControllerConfig (its fields come from PARAMETER_SPECS)."""

    @classmethod
    def tracking(cls, **overrides):
        """Return the paper's tracking-control settings (k_p = k_pl = 10 fixed)."""
        base = dict(variant='tracking', kp_initial=10.0, kp_final=10.0)
        base.update(overrides)
        return cls(**base)

    @classmethod
    def from_dict(cls, values):
        """Return a validated config from a mapping (unknown names refused)."""
        unknown = sorted(set(values) - set(_SPECS))
        if unknown:
            raise ConfigError(f'unknown parameter(s) {unknown}; known: {sorted(_SPECS)}')
        cfg = cls(**dict(values))
        cfg.hidden_sizes = tuple(cfg.hidden_sizes)
        cfg.validate()
        return cfg

    def to_dict(self):
        """Return the settings as a plain dict."""
        return dataclasses.asdict(self)

    def replace(self, **changes):
        """Return a validated copy with some settings changed."""
        cfg = dataclasses.replace(self, **changes)
        cfg.hidden_sizes = tuple(cfg.hidden_sizes)
        cfg.validate()
        return cfg

    def validate(self):
        """Raise ConfigError naming parameter, value and allowed range if invalid."""
        for spec in PARAMETER_SPECS:
            _check(spec, getattr(self, spec.name))
        if not self.hidden_sizes:
            raise ConfigError('hidden_sizes = () must name at least one hidden layer')
        if self.sat_width > self.region_bound:
            raise ConfigError(f'sat_width = {self.sat_width} must be <= region_bound = '
                              f'{self.region_bound} (eq19: a_i <= b_i)')
        if self.observer_sat_width > self.observer_bound:
            raise ConfigError(
                f'observer_sat_width = {self.observer_sat_width} must be <= observer_bound '
                f'= {self.observer_bound} (eq19: a_li <= b_li)')
        return self


#: Every controller setting (see PARAMETER_SPECS for units and ranges); one
#: field per spec, in table order, with the spec's default.
ControllerConfig = dataclasses.make_dataclass(
    'ControllerConfig',
    [(s.name, tuple if s.type.endswith('_array') else PARAM_TYPES[s.type],
      dataclasses.field(default=s.default)) for s in PARAMETER_SPECS],
    bases=(_ConfigMethods,),
    namespace={'__doc__': 'Every controller setting (PARAMETER_SPECS: units, ranges).',
               '__module__': __name__})


def _check(spec, value):
    """Raise ConfigError if ``value`` does not fit its ParamSpec."""
    reason = spec.problem(value)
    if reason:
        raise ConfigError(reason)
