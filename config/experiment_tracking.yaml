# Tracking control for the `experiment` executable: the overrides applied on top of
# config/tracking.yaml (the paper's Section 4 settings), passed as a second --params-file:
#   controller --ros-args --params-file config/tracking.yaml --params-file config/experiment_tracking.yaml
# Only alpha_* = 4.0 and beta_* = 0.1 (all four of each) and learning_error_limit differ from
# the paper.
# Why (measured by the lead with the real core on a kinematic UR5e plant, pre-trained on
# 3000 samples within +-0.3 rad of home, head_ridge 1e-3; home -> initial position ->
# 3 laps of the lemniscate, T = 20 s, dt = 2 ms; RMS |dx| of the last lap):
#   with the paper's alpha = beta = 1 (eta = 0.01 per_step) the e-modification leakage
#   beta ||dx|| W of eq9-eq261 collapses J_hat towards 0 once the arm leaves the
#   pre-training region and tracking control diverges (160 mm);
#   alpha = 4, beta = 0.1: tracking 1.74 mm (96 % of the lap within 2b; learning frozen
#   15.9 mm), region 1.59 mm (100 % within 2b; frozen 2.96 mm).
# The MuJoCo closed loop of this package agrees (docs/experiment.md): paper gains, tracking
# diverges (194 mm) and region ends in a non-finite fault; these gains over ROS in lockstep
# (scripts/run_experiment.sh): tracking 1.48 mm, region 1.52 mm with 100 % within 2b.
# Not alpha 256, beta 0.001, the cell the gain rule of `benchmark sweep` picks in-process
# (docs/gains.md): with it the ROS experiment (lockstep, machine load 20-36) diverged at
# 16 s of sim time, and in-process it diverges under the camera sensing condition.
# learning_error_limit 0.01 m (not in the paper; the update laws see the error limited to
# 10 mm, the control law the whole error; docs/sensing.md): after grasping a 0.15 m tool the
# 150 mm error collapsed J_hat and the path was lost (in-process, quick circle, seed 0:
# 187 mm last lap; with the limit 6.4 mm); 0.03 m did not recover (162 mm). Cost with ideal
# sensing and no tool: lemniscate 2.75 -> 3.02 mm, circle 5.02 -> 5.10 mm (quick laps).
dlc_controller:
  ros__parameters:
    learning_error_limit: 0.01
    alpha_module_input: 4.0
    alpha_module_output: 4.0
    alpha_tracking_input: 4.0
    alpha_tracking_output: 4.0
    beta_module_input: 0.1
    beta_module_output: 0.1
    beta_tracking_input: 0.1
    beta_tracking_output: 0.1
