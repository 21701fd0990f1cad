"""sim_bridge: a MuJoCo UR5e standing in for the robot and its ROS 2 driver."""
