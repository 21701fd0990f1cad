# Desired trajectory of the paper's experiment (Matsuno and Cheah, Section 4;
# DESIGN.md section 5): minimum-jerk approach from the initial position
# [-0.4070, -0.3000, 0.1940] m to the lemniscate start c + r1, then laps of the
# lemniscate of Bernoulli with T = 20 s.
# Use: ros2 run dlc_ros trajectory --ros-args --params-file config/trajectory.yaml
dlc_trajectory:
  ros__parameters:
    kind: lemniscate            # lemniscate | move | circle
    rate: 100.0                 # Hz, sampling of the published points
    publish_on_start: true      # else publish on ~/start (std_srvs/Trigger)
    period: 20.0                # s per lap (lemniscate, circle)
    laps: 1
    centre: [-0.5, -0.3, -0.1]  # m, c
    r1: [0.1, 0.01, 0.05]       # m
    r2: [0.01, 0.05, 0.1]       # m
    use_approach: true          # move initial_position -> c + r1 first
    initial_position: [-0.4070, -0.3000, 0.1940]
    approach_duration: 5.0      # s
    use_start_position: false   # prepend a move from start_position (e.g. home)
    start_position: [0.2672, -0.5157, 0.5309]
    start_duration: 5.0         # s, start_position -> initial_position
    goal: [0.2672, -0.5157, 0.5309]   # move
    move_duration: 5.0                # s, move
    circle_centre: [0.2672, -0.5157, 0.4809]
    circle_radius: 0.05               # m
    circle_normal: [0.0, 0.0, 1.0]
