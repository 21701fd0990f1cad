"""
rclpy plumbing shared by the dlc_ros nodes.

``conversions`` message <-> numpy, ``parameters`` ROS parameters declared from
specs and vetted on change, ``diagnostics`` the ``/diagnostics`` status board.
"""
