# Region control for the `experiment` executable: the overrides applied on top of
# config/region.yaml (the paper's Section 4 settings), passed as a second --params-file:
#   controller --ros-args --params-file config/region.yaml --params-file config/experiment_region.yaml
# What differs from the paper, and why (docs/gains.md has the evidence and the commands):
# - alpha_* = 4, beta_* = 0.1 (chosen 17 Dec by the admissibility rule of docs/gains.md: no
#   diverged or lost run in the quick condition grid, every condition x lemniscate/circle x 3
#   seeds, then the most accurate). alpha 4096 / beta 0.001 is more accurate with exact
#   sensing (ROS experiment tracking 0.09 mm vs 1.6 mm) but lost the fast circle under the
#   camera condition (2 of 3 seeds) and after a 0.15 m tool grasp (3 of 3): it is shipped as
#   config/experiment_high_gain.yaml for exact sensing and a fixed tool (experiment --config).
# - learning_gain_limit kappa = 0.16 (eqB4 of update_laws.bounded_step: each layer's alpha is
#   divided by 1 + g alpha r / kappa, so the learning loop's gain per control step stays below
#   kappa whatever the speed and the sensor's rate): a safety net at these gains, needed above.
#   Without kappa, alpha >= 64 diverges under camera sensing and alpha 1024 on the lemniscate
#   approach.
# - The same learning gains as tracking control (the rule ranks the tracking variant).
# - region_error_limit xi_max = 0.03 m (eqR1, controller.py): the region error of eq17 is
#   clipped per axis to +-0.03 m (reached at |dx_i| ~ 3.2 mm), so a few-cm error gives a
#   bounded command instead of tripping command_norm_limit (the cubic dx^3 / b^2 gives
#   100 rad/s at 3 cm). Inside 3.2 mm the law is the paper's. Why 0.03 and not 0.1 (17 Dec,
#   issue 14, docs/sensing.md): beyond the clip the region term is a constant push, a relay;
#   at 0.1 it drove the joints to the velocity limit and, with a late pose (camera: 60 Hz,
#   30 ms), the relay and the delay kept a 4-30 mm oscillation (quick lemniscate, seed 0:
#   18.4 mm last lap) and lost the circle after a tool grasp; at 0.03 no cell of the quick
#   condition grid fails (camera 1.80 / 2.30 mm, camera+tool 2.69 / 2.63 mm) and exact
#   sensing is unchanged; 0.01-0.02 lose the fast circle's first lap under camera (34-40 mm).
# - ks = 0.01 m/s (the paper: 0.001; 17 Dec 2nd session, docs/gains.md 0c): k_s sat(dx) of
#   eq16 is the only force near the bound (the region error vanishes at b: at 1.1 b it is
#   0.21 x 1.1 mm), so the feedforward's error (J J_hat^+ - I) xdot_d, beyond k_s, pushes the
#   error out of the region. In-process (lemniscate, ideal, seed 0) the last lap within 1.1 b
#   went from 26.5 % to 100 %; in the quick condition grid every cell improved (camera+tool
#   2.69 / 2.63 -> 1.47 / 1.82 mm) and none was lost; ROS experiment region (3 laps): last
#   lap 0.68 mm, 100 % within 1.1 b (32 % at ks 0.001).
# - learning_error_limit stays 0 (the paper's laws; tracking control: 0.01). From the paper's
#   initial position with no approach (bench lemniscate_from_initial) these settings converge
#   (lap 2 0.75 mm; test/test_region_from_initial_position.py); alpha >= 16 loses that start
#   unless the laws' error is capped at 0.01 m, but the cap made the quick condition grid's
#   worst cell worse (circle camera+tool 1.82 -> 1.97 mm), so it is off (docs/gains.md 0e).
# - The paper's alpha = beta = 1: the e-modification leakage beta ||dx|| W of eq9-eq261
#   collapses J_hat towards 0 away from the pre-training region (tracking diverges, 194 mm).
# - jacobian_sigma_floor 0.15 m/rad (eqP1, controller.py): below it the tracking layers also
#   follow the gradient of sigma_min(J_hat). At alpha 4 without it sigma_min(J_hat) fell ~10 %
#   per lemniscate lap until J_hat went singular at lap 37 (in-process). At alpha 4096: without it the circle (T = 10 s) collapses at
#   lap 5 (143 mm, sigma_min 0.26 -> 0); with it 8 laps end at 0.52 mm, the lemniscate
#   3 laps at 0.077 mm (0.088 without), the Lissajous figure unchanged (docs/gains.md 0.7).
dlc_controller:
  ros__parameters:
    alpha_module_input: 4.0
    alpha_module_output: 4.0
    alpha_tracking_input: 4.0
    alpha_tracking_output: 4.0
    beta_module_input: 0.1
    beta_module_output: 0.1
    beta_tracking_input: 0.1
    beta_tracking_output: 0.1
    learning_gain_limit: 0.16
    jacobian_sigma_floor: 0.15
    region_error_limit: 0.03
    ks: 0.01
