# Region control for the `experiment` executable: the overrides applied on top of
# config/region.yaml (the paper's Section 4 settings), passed as a second --params-file:
#   controller --ros-args --params-file config/region.yaml --params-file config/experiment_region.yaml
# What differs from the paper, and why (docs/gains.md has the evidence and the commands):
# - alpha_* = 4096, beta_* = 0.001 with learning_gain_limit kappa = 0.16 (eqB4 of
#   update_laws.bounded_step: each layer's alpha is divided by 1 + g alpha r / kappa, so the
#   learning loop's gain per control step stays below kappa whatever the speed and the
#   sensor's rate). Chosen by `benchmark sweep` over lemniscate, circle, lissajous x seeds
#   0-2 x {ideal, camera} sensing (same gains in every condition): no run failed; in-process
#   2-lap last-lap RMS ideal 0.10 / 0.29 / 0.048 mm, camera 0.71 / 2.3 / 0.39 mm (means).
#   Without kappa, alpha >= 64 diverges under camera sensing and alpha 1024 on the lemniscate
#   approach; kappa 0.32 fails under camera, kappa 0.08 is 2x worse on the circle.
# - The same learning gains as tracking control (the sweep ranks the tracking variant;
#   in-process deep_region on the lemniscate, ideal, seed 0, k_p ramp on the plan clock:
#   lap 2 1.29 mm RMS, 95 % of it with every axis within 1.1 b).
# - region_error_limit xi_max = 0.1 m (eqR1, controller.py): the region error of eq17 is
#   clipped per axis to +-0.1 m (reached at |dx_i| ~ 4.7 mm), so a few-cm error gives a
#   bounded command instead of tripping command_norm_limit (the cubic dx^3 / b^2 gives
#   100 rad/s at 3 cm). Inside 4.7 mm the law is the paper's.
# - The paper's alpha = beta = 1: the e-modification leakage beta ||dx|| W of eq9-eq261
#   collapses J_hat towards 0 away from the pre-training region (tracking diverges, 194 mm).
# - jacobian_sigma_floor 0.15 m/rad (eqP1, controller.py): below it the tracking layers also
#   follow the gradient of sigma_min(J_hat). Without it the circle (T = 10 s) collapses at
#   lap 5 (143 mm, sigma_min 0.26 -> 0); with it 8 laps end at 0.52 mm, the lemniscate
#   3 laps at 0.077 mm (0.088 without), the Lissajous figure unchanged (docs/gains.md 0.7).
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
    jacobian_sigma_floor: 0.15
    region_error_limit: 0.1
