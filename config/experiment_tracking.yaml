# Tracking control for the `experiment` executable: the overrides applied on top of
# config/tracking.yaml (the paper's Section 4 settings), passed as a second --params-file:
#   controller --ros-args --params-file config/tracking.yaml --params-file config/experiment_tracking.yaml
# What differs from the paper, and why (docs/gains.md has the evidence and the commands):
# - alpha_* = 2048, beta_* = 0.001 with learning_step_exponent p = 2 (17 Dec, 4th session,
#   docs/gains.md top section). eqB6 (update_laws.step_length_factor) scales the learning
#   time of a step longer than control_period T_s by (T_s / dt)^2, as the boundary layer's
#   gain falls with the step (eqS2): a 60 Hz camera pose step learns like alpha 30, a 500 Hz
#   step like alpha 2048. Without it one alpha had to serve both: alpha 4 (the default until
#   now, beta 0.1) learned slowly with exact sensing (circle 0.17 mm, A3 0.036 mm), and
#   alpha >= 64 rang under the camera (quick circle 5-8 mm at 64, seed 0). weight_rate_limit
#   stays 1 (eqB2): at 3 or 10 the tool grasp lost the path at alpha 2048 (quick circle, A5
#   3 of 3 seeds, deep 1 of 3; quick lemniscate at 10, 3 of 3). alpha 4096 / beta 0.001
#   without eqB6, with kappa 0.16, is still config/experiment_high_gain.yaml.
# - learning_gain_limit kappa = 0 (the paper's alpha; eqB4 off), chosen 17 Dec (2nd session)
#   on the quick condition grid at alpha 4 (docs/gains.md 0b): kappa = 0.16 cost the fast
#   circle (ideal 7.95 vs 5.2 mm, camera+tool 22.6 vs 12.0 mm) and lost nothing without it;
#   alpha 16-256 with kappa 0.16, 0.08 or 0 were more accurate on some cells but worse in
#   the worst one (camera / camera+tool circle). kappa is the safety net of the high-gain
#   profile (config/experiment_high_gain.yaml: alpha >= 64 diverges under camera without it).
#   Region control keeps kappa 0.16 (config/experiment_region.yaml; docs/gains.md 0b).
#   Still 0 at alpha 2048 with eqB6: kappa 2 was less accurate with exact sensing (circle
#   0.037 mm at nu 10, against 0.024 mm at nu 3 without it; seed 0, docs/gains.md top section).
# - ks = 0.03 m/s with the boundary layer robust_layer_steps c = 8 (17 Dec, 3rd session,
#   docs/gains.md 0f): eq16a's robust term k_s sgn(dx) is a relay; k_s sat(dx; phi) (eqS1,
#   control_law.py) with phi = max(robust_boundary_layer, c k_s dt) (eqS2: 0.48 mm at 500 Hz,
#   4 mm with a 60 Hz pose under pose matching) keeps its accuracy without the chatter.
#   Quick condition grid (24 runs per controller): deep_tracking worst cell 12.0 mm at the
#   paper's ks 0.001 -> 1.63 mm, none lost; joint velocity command change per step at most
#   2.6x that of ks 0.001 in every cell (0.6x with exact sensing), where ks 0.03 with sgn was
#   about 50x (0.096 rad/s RMS in ROS, 0d). c = 6 was more accurate (worst 1.34 mm) but 3.7x
#   under the camera; c = 4 6x. The observers (eq1a) keep sgn (ksl 0.001): control_law.py.
# - The paper's alpha = beta = 1: the e-modification leakage beta ||dx|| W of eq9-eq261
#   collapses J_hat towards 0 away from the pre-training region (tracking diverges, 194 mm).
# - learning_error_limit 0.01 m (not in the paper; the update laws see the error limited to
#   10 mm, the control law the whole error; docs/sensing.md): after grasping a 0.15 m tool the
#   150 mm error collapsed J_hat and the path was lost (in-process, quick circle, seed 0:
#   187 mm last lap; with the limit 6.4 mm); 0.03 m did not recover (162 mm). Cost with ideal
#   sensing and no tool: lemniscate 2.75 -> 3.02 mm, circle 5.02 -> 5.10 mm (quick laps;
#   all measured at the earlier alpha 4, beta 0.1).
# - jacobian_sigma_floor 0.15 m/rad (eqP1, controller.py): below it the tracking layers also
#   follow the gradient of sigma_min(J_hat). At alpha 4 without it sigma_min(J_hat) fell ~10 %
#   per lemniscate lap until J_hat went singular at lap 37 (in-process). At alpha 4096: without it the circle (T = 10 s) collapses at
#   lap 5 (143 mm, sigma_min 0.26 -> 0); with it 8 laps end at 0.52 mm, the lemniscate
#   3 laps at 0.077 mm (0.088 without), the Lissajous figure unchanged (docs/gains.md 0.7).
dlc_controller:
  ros__parameters:
    learning_error_limit: 0.01
    alpha_module_input: 2048.0
    alpha_module_output: 2048.0
    alpha_tracking_input: 2048.0
    alpha_tracking_output: 2048.0
    beta_module_input: 0.001
    beta_module_output: 0.001
    beta_tracking_input: 0.001
    beta_tracking_output: 0.001
    learning_step_exponent: 2.0
    jacobian_sigma_floor: 0.15
    ks: 0.03
    robust_layer_steps: 8.0
