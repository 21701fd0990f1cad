# Region control of the paper's experiment (Matsuno and Cheah, Section 4):
# eq1, eq9, eq10, eq25, eq261 with control law eq16; eta = 0.01, all alpha = beta = 1,
# k_p = k_pl ramped 0.01 -> 10 over T = 20 s (smooth cubic), k_s = k_sl = 0.001,
# b = b_l = a = a_l = 0.001 m, N = 2; 3-24-24-24-3 sigmoid networks per Jacobian column.
# Not from the paper: weight_step bounded (exact leakage, normalised rate; the paper
# integrates nothing explicitly; weight_step: euler is plain explicit Euler).
# Use: ros2 run dlc_ros controller --ros-args --params-file config/region.yaml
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
    learning_error_limit: 0.0     # m; 0 = the paper's laws (docs/sensing.md: grasping a tool)
    learning_gain_limit: 0.0       # eqB4 off: the paper's alpha (experiment_*.yaml: 0.16)
    learning_step_exponent: 0.0    # eqB6 off: every step learns for its dt (experiment_tracking.yaml: 2)
    jacobian_sigma_floor: 0.0      # eqP1 off: the paper's laws (experiment_*.yaml: 0.15)
    alpha_module_input: 1.0
    alpha_module_output: 1.0
    alpha_tracking_input: 1.0
    alpha_tracking_output: 1.0
    beta_module_input: 1.0
    beta_module_output: 1.0
    beta_tracking_input: 1.0
    beta_tracking_output: 1.0
    kp_initial: 0.01
    kp_final: 10.0
    kp_ramp_duration: 20.0
    kp_ramp_start_time: 0.0
    kp_before_ramp: final          # k_p before the ramp starts (the approach, not in the paper)
    ks: 0.001
    ksl: 0.001
    robust_boundary_layer: 0.0     # tracking control only (eqS1/eqS2); region uses sat_width
    robust_layer_steps: 0.0
    region_bound: 0.001
    observer_bound: 0.001
    sat_width: 0.001
    observer_sat_width: 0.001
    region_exponent: 2
    region_error_limit: 0.0        # eqR1 off: the paper's eq17 (experiment_region.yaml: 0.03)
    damping_sigma_threshold: 0.02
    damping_max: 0.02
    max_joint_velocity: 1.0
    command_norm_limit: 50.0
    weight_norm_limit: 10000.0
    core_kernel: auto               # numba when it imports, else numpy (docs/realtime.md)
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
    pose_matching: false          # true for a slow, late pose (camera): docs/sensing.md
    pose_noise_std: 0.0           # the pose sensor's noise (m), for A4: docs/sensing.md
    dt_min: 0.000001
    dt_max: 0.1
    repeat_answer_gap: 0.05
    weights_file: ''
    autosave_path: ''
    autosave_period: 60.0
    diagnostics_decimation: 1       # diagnostic topics every N-th step (docs/realtime.md)
    record_tap: ''                  # in-process recording spool, off (docs/realtime.md, recorder --tapped/--merge)
    publish_diagnostics_rate: 2.0
    watchdog_rate: 20.0
    hardware_id: ur5e
    trajectory_durability: volatile   # or transient_local (latched plans)
    # no motion nobody asked for, trajectory admission (docs/interface.md)
    position_jump_tolerance: 0.01     # rad beyond speed limit x dt: robot reset/moved -> hold
    check_reach: true                 # refuse points beyond the arm's reach
    max_trajectory_speed: 1.0         # m/s implied by the interpolated trajectory
    max_trajectory_acceleration: 5.0  # m/s^2
    max_start_delay: 30.0             # s a header.stamp may lie ahead of the joint-state clock
    max_start_age: 1.0                # s it may lie behind
