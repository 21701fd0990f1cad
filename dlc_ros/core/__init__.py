"""
Numpy core of the deep-Jacobian controller (no rclpy), one idea per module.

network (column networks, eq000/eq0000), activations, error_functions
(eq17, eq19, eq11, k_p ramp), control_law (eq16/eq16a), observers
(eq1/eq1a, implicit correction), update_laws (eq9, eq10, eq25, eq261),
safety (damped pseudo-inverse, velocity scaling, finiteness), config
(ControllerConfig, PARAMETER_SPECS), controller (DeepJacobianController),
weights_io and dataset (.npz files), pretrain (offline fit, Section 4).
"""
