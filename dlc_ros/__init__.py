"""
dlc_ros: Lyapunov-based deep learning Jacobian control for ROS 2.

The learning controller of Matsuno and Cheah, "Lyapunov-Based Deep Learning
Control for Robots with Unknown Jacobian" (shared/paper).  ``dlc_ros.core``
is plain numpy (no rclpy); ``dlc_ros.nodes`` are thin rclpy wrappers.
"""
