# Parameters of the MuJoCo arm simulator node (sim_bridge), DESIGN.md section 3.
# Descriptions, units and ranges: sim_bridge/sim_params.py (`ros2 param describe /sim <name>`).
sim:
  ros__parameters:
    robot: ur5e                     # dlc_ros.robots description (read-only)
    mode: lockstep                  # realtime | lockstep (read-only)
    publish_rate: 500.0             # Hz, one control period per publish (read-only)
    physics_timestep: 0.001         # s, 2 substeps per 2 ms period (read-only)
    # initial_positions: not set, so the robot's home pose (UR5e: the paper's
    # home, x ~ [0.2672, -0.5157, 0.5309] m); set one value per joint to override.
    lockstep_timeout: 0.5           # s wall: advance without a command after this long
    lockstep_wait_for_first_command: true
    command_timeout_enabled: true   # zero the velocity when commands stop (UR driver); false: hold
    command_timeout: 0.1            # s sim time without a valid command, then zero velocity
    pose_noise_std: 0.0             # m, Gaussian noise on the published tool0 position
    pose_delay_steps: 0             # fault injection: pose this many periods old, stamped fresh
    pose_rate: 0.0                  # Hz pose sensor rate (0: one pose per period)
    pose_latency: 0.0               # s, pose stamped at measurement, published this much later
    tool_offset: [0.0, 0.0, 0.0]    # m, tool tip in the tool0 frame (measured + controlled point)
    joint_noise_std: 0.0            # rad, noise on published joint positions
    pose_drop_probability: 0.0      # pose message loss (fault tests)
    seed: 0
    publish_jacobian: true          # /sim/jacobian, evaluation only
    joint_state_last: true          # joint state after pose and jacobian (docs/realtime.md)
    record_tap: ''                  # in-process recording spool, off (docs/realtime.md, recorder --tapped/--merge)
    diagnostics_period: 0.5         # s wall
    marker_rate: 30.0               # Hz sim time, /sim/markers for Foxglove/RViz (0: off)
    marker_trail_length: 150        # tool positions in the trail (5 s at 30 Hz)
