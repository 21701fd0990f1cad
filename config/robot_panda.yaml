# The Franka Emika Panda (dlc_ros/robots/panda.py) for the simulator and the controller,
# applied after the controller's config/<variant>.yaml (and experiment_<variant>.yaml):
#   ros2 run dlc_ros sim --ros-args --params-file config/robot_panda.yaml
#   ros2 run dlc_ros controller --ros-args --params-file config/tracking.yaml \
#       --params-file config/robot_panda.yaml
#   experiment --robot panda   (passes this file to both)
# All seven joints are controlled: the arm is redundant for the 3-D position and the damped
# pseudo-inverse of the learned Jacobian picks the least-norm joint velocity.
sim:
  ros__parameters:
    robot: panda
dlc_controller:
  ros__parameters:
    robot: panda
    hardware_id: panda
    joint_names: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5,
                  panda_joint6, panda_joint7]
    controlled_joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5,
                        panda_joint6, panda_joint7]
