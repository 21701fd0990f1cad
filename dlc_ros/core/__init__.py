"""
Numpy core of the deep-Jacobian controller (no rclpy), one idea per module.

The method is the one of K. Matsuno and C. C. Cheah, "Lyapunov-Based Deep
Learning Control for Robots with Unknown Jacobian" (the paper); this is the
one place that cites it by name, the modules refer to "the paper".

Equation labels.  Docstrings name equations by the paper's LaTeX label
names, not by printed numbers (the source labels them unevenly): eq00 the
kinematics xdot = J(q) qdot, eq0 its column form, eq000 / eq0000 the column
networks and the estimated Jacobian J_hat(q) they give, eq1 the module
observers (estimated velocity of module l), eq9 / eq10 the update laws of the
estimated-error modules (inner weights W_l, output heads Wo_l), eq25 / eq261
the update laws of the last two (tracking-error) layers W_{n-1} and W_n (one
align block, two labels), eq11 the region potential, eq17 the region error,
eq19 the saturation, eq16 the control law; a suffix ``a`` (eq1a, eq9a,
eq10a, eq25a, eq261a, eq16a) marks the tracking-error variant of the
remark after Theorem 1 (sign instead of saturation, Delta x instead of
Delta xi), ``ab`` (eq9ab, eq10ab) its potentials.  Section 4 is the paper's
experiment (settings in config/region.yaml and config/tracking.yaml).

Modules: network (column networks, eq000/eq0000), activations,
error_functions (eq17, eq19, eq11, k_p ramp), control_law (eq16/eq16a),
observers (eq1/eq1a, implicit correction), update_laws (eq9, eq10, eq25,
eq261), safety (damped pseudo-inverse, velocity scaling, finiteness),
pipeline (the one step of every controller), registry, config
(ControllerConfig, PARAMETER_SPECS), controller (DeepJacobianController),
weights_io and dataset (.npz files), pretrain (offline fit, Section 4),
baselines (issue-8 comparison controllers).  Nothing here knows which arm it
drives: sizes come from the caller, a known structure (A2) is passed in.
"""
