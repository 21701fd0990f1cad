# Parameters of the MuJoCo UR5e simulator node (sim_bridge), DESIGN.md section 3.
sim:
  ros__parameters:
    mode: lockstep
