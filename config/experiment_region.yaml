# Region control for the `experiment` executable: config/region.yaml (the paper's
# Section 4 settings) except alpha_* = 4.0 and beta_* = 0.1 (all four of each).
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
# Use: experiment --variant region (or controller --ros-args --params-file this file)
dlc_controller:
  ros__parameters:
    variant: region
    hidden_sizes: [24, 24, 24]
    activation: sigmoid
    init_seed: 0
    init_scale: 1.0
    learning_enabled: true
    estimated_error_learning: true
    eta: 0.01
    eta_mode: per_step
    control_period: 0.002
    max_step_dt: 0.05
    weight_step: bounded
    weight_rate_limit: 1.0
    alpha_module_input: 4.0
    alpha_module_output: 4.0
    alpha_tracking_input: 4.0
    alpha_tracking_output: 4.0
    beta_module_input: 0.1
    beta_module_output: 0.1
    beta_tracking_input: 0.1
    beta_tracking_output: 0.1
    kp_initial: 0.01
    kp_final: 10.0
    kp_ramp_duration: 20.0
    kp_ramp_start_time: 0.0
    ks: 0.001
    ksl: 0.001
    region_bound: 0.001
    observer_bound: 0.001
    sat_width: 0.001
    observer_sat_width: 0.001
    region_exponent: 2
    damping_sigma_threshold: 0.02
    damping_max: 0.02
    max_joint_velocity: 1.0
    command_norm_limit: 50.0
    weight_norm_limit: 10000.0
    # node plumbing
    controller_type: deep
    robot: ur5e
    joint_names: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint,
                  wrist_1_joint, wrist_2_joint, wrist_3_joint]
    controlled_joints: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint]
    joint_state_timeout: 0.5
    pose_timeout: 0.5
    pose_max_age: 0.05
    sync_pose: true
    dt_min: 0.000001
    dt_max: 0.1
    repeat_answer_gap: 0.05
    weights_file: ''
    autosave_path: ''
    autosave_period: 60.0
    diagnostics_decimation: 1       # diagnostic topics every N-th step (docs/realtime.md)
    publish_diagnostics_rate: 2.0
    watchdog_rate: 20.0
    hardware_id: ur5e
    trajectory_durability: volatile   # or transient_local (latched plans)
    # no motion nobody asked for, trajectory admission (docs/interface.md)
    position_jump_tolerance: 0.01     # rad beyond speed limit x dt: robot reset/moved -> hold
    check_reach: true                 # refuse points beyond the arm's reach
    max_trajectory_speed: 1.0         # m/s implied by the interpolated trajectory
    max_trajectory_acceleration: 2.0  # m/s^2
    max_start_delay: 30.0             # s a header.stamp may lie ahead of the joint-state clock
    max_start_age: 1.0                # s it may lie behind
