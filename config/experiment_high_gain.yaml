# High learning gains for exact sensing and a fixed tool: an extra controller params file on
# top of config/experiment_<variant>.yaml, e.g.
#   experiment --variant tracking --config config/experiment_high_gain.yaml
# alpha_* = 4096, beta_* = 0.001 and learning_gain_limit kappa = 0.16 (eqB4: needed at this
# alpha, which diverges under camera sensing without it; the defaults have kappa = 0), with the
# base files' jacobian_sigma_floor 0.15. Measured 17 Dec (docs/gains.md):
# - ROS experiment, 3 laps, exact sensing: tracking last lap 0.09 mm RMS (the default alpha 4:
#   about 1.6 mm); region 1.30 mm, 94 % of the last lap within 1.1 b.
# - NOT safe under a late camera-like pose or after grasping an unknown tool: in the quick
#   condition grid deep_tracking lost the fast circle (T = 5 s) under the camera condition
#   for 2 of 3 seeds and after a 0.15 m tool grasp for 3 of 3 (README "Which controller when").
dlc_controller:
  ros__parameters:
    alpha_module_input: 4096.0
    alpha_module_output: 4096.0
    alpha_tracking_input: 4096.0
    alpha_tracking_output: 4096.0
    beta_module_input: 0.001
    beta_module_output: 0.001
    beta_tracking_input: 0.001
    beta_tracking_output: 0.001
    learning_gain_limit: 0.16
