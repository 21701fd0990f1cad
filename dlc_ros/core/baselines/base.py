"""
Shared step pipeline of the baseline controllers (issue 8).

Every baseline has the interface of
:class:`dlc_ros.core.controller.DeepJacobianController` (``reset(x)``,
``step(q, qdot, x, x_d, xdot_d, dt, t) -> StepResult``, ``jacobian(q)``,
``learning_enabled``) and applies the core's safety factors in the core's
order (dlc_ros.core.safety): input finiteness, damped pseudo-inverse,
control law, command finiteness and ``command_norm_limit``, whole-vector
scaling to ``max_joint_velocity``.  A subclass supplies the Jacobian
estimate, the control law and the learning step:

- :meth:`_estimate` (p, m) from the current parameters (may first absorb the
  newest measurement, as the secant estimators do);
- :meth:`_command` (m,), default resolved-rate control
  ``qdot = J^+ (xdot_d - k_p dx)``;
- :meth:`_learn` returning the new parameters (or None), computed from the
  same pre-update parameters as the command; a non-finite result or one
  whose norm exceeds ``weight_norm_limit`` is refused, the old parameters
  kept (WARN).

k_p follows the core's Section 4 schedule (``kp_ramp`` of the config).
"""

import math

import numpy as np

from dlc_ros.core.config import ControllerConfig
from dlc_ros.core.controller import ERROR, OK, StepResult, WARN
from dlc_ros.core.error_functions import kp_ramp, tracking_potential
from dlc_ros.core.safety import (all_finite, condition_number, damped_pinv, input_problem,
                                 scale_to_velocity_limit, step_inputs)


class BaselineController:
    """Base class: input gate, safety factors and StepResult of a baseline."""

    #: Short name used by the benchmark table and the controller factory.
    name = 'baseline'
    #: True when the Jacobian comes from outside (A0): a bad one is bad
    #: input and does not latch a fault.
    jacobian_is_input = False

    def __init__(self, config=None, num_joints=3, task_dim=3):
        """Keep the validated shared settings (safety limits, k_p schedule)."""
        self.config = (config or ControllerConfig.tracking()).validate()
        self.num_joints = int(num_joints)
        self.task_dim = int(task_dim)
        self.learning_enabled = True
        self.fault = ''

    # ------------------------------------------------------------ interface
    def reset(self, x):
        """Start a new run at measured position x (p,); learned state is kept."""

    def jacobian(self, q):
        """Return the current Jacobian estimate at q (m,), shape (p, m)."""
        raise NotImplementedError

    def parameters(self):
        """Return the learned parameters as a list of arrays (for norms)."""
        return []

    def set_parameters(self, arrays):
        """Replace the learned parameters (same layout as :meth:`parameters`)."""

    def learning_state_labels(self):
        """Return the labels of StepResult.learning_state(), in order."""
        names = [f'weight_norm/{n}' for n in self.parameter_names()]
        return names + ['kp', 'potential/tracking', 'cond', 'damped', 'velocity_scaled',
                        'learning_applied']

    def parameter_names(self):
        """Return one name per array of :meth:`parameters`."""
        return [f'P{i + 1}' for i in range(len(self.parameters()))]

    def clear_fault(self):
        """Clear a latched fault (parameters are kept)."""
        self.fault = ''

    # -------------------------------------------------------- subclass hooks
    def _estimate(self, q, qdot, x, dt):
        return self.jacobian(q)

    def _command(self, J, J_pinv, x_d, xdot_d, dx, kp):
        return J_pinv @ (xdot_d - kp * dx)

    def _learn(self, q, qdot, x, dx, J, dt):
        return None

    # ----------------------------------------------------------------- step
    def _norms(self):
        return np.array([math.sqrt(float(np.vdot(a, a))) for a in self.parameters()])

    def _error(self, reason, kp=math.nan, latch=False):
        if latch:
            self.fault = reason
        m, p = self.num_joints, self.task_dim
        return StepResult(np.zeros(m), False, ERROR, reason, np.full((p, m), np.nan),
                          np.full(p, np.nan), np.zeros((0, p)), kp, np.full(1, np.nan),
                          math.nan, False, False, self._norms())

    def step(self, q, qdot, x, x_d, xdot_d, dt, t):
        """
        Run one control (+ learning) step; return a StepResult.

        q, qdot (m,) rad, rad/s measured; x, x_d (p,) m; xdot_d (p,) m/s;
        dt (s) > 0 since the previous step; t (s) since the trajectory
        started (k_p schedule).  ``estimated_errors`` is empty (0, p): the
        baselines have no estimated-error modules.
        """
        c = self.config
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

        J = self._estimate(q, qdot, x, dt)
        if not all_finite(J):
            return self._error('non-finite Jacobian estimate',
                               latch=not self.jacobian_is_input)
        kp = kp_ramp(t - c.kp_ramp_start_time, c.kp_initial, c.kp_final, c.kp_ramp_duration)
        dx = x - x_d
        J_pinv, sv, damped = damped_pinv(J, c.damping_sigma_threshold, c.damping_max)
        qdot_cmd = self._command(J, J_pinv, x_d, xdot_d, dx, kp)
        cmd_norm = math.sqrt(float(np.dot(qdot_cmd, qdot_cmd)))
        if not math.isfinite(cmd_norm):
            return self._error('non-finite joint velocity command', kp, latch=True)
        if cmd_norm > c.command_norm_limit:
            return self._error(f'command norm {cmd_norm:.4g} rad/s exceeds '
                               f'command_norm_limit = {c.command_norm_limit}', kp, latch=True)
        qdot_cmd, scaled = scale_to_velocity_limit(qdot_cmd, c.max_joint_velocity)

        reasons = []
        learned = False
        if self.learning_enabled:
            new = self._learn(q, qdot, x, dx, J, min(dt, c.max_step_dt))
            if new is not None:
                norms = [math.sqrt(float(np.vdot(a, a))) for a in new]
                if all(math.isfinite(v) and v <= c.weight_norm_limit for v in norms):
                    self.set_parameters(new)
                    learned = True
                else:
                    reasons.append('update non-finite or over weight_norm_limit '
                                   '(rejected, parameters kept)')
        if damped:
            reasons.append(f'near singularity (sigma_min {sv[-1]:.3g} m/rad): damped')
        if scaled:
            reasons.append('joint velocity limit: command scaled')
        return StepResult(qdot_cmd, True, WARN if reasons else OK, '; '.join(reasons), J, dx,
                          np.zeros((0, p)), kp, np.array([tracking_potential(dx)]),
                          condition_number(sv), damped, scaled, self._norms(), learned)
