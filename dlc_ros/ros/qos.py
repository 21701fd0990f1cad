"""
QoS profiles of the dlc_ros topics (DESIGN.md section 2).

The desired trajectory is latched: RELIABLE + TRANSIENT_LOCAL on both the
trajectory publisher and the controller's subscription, so a controller
started after the trajectory node still receives the last trajectory (depth 1
on the publisher keeps only the latest).  A command-line publisher must then
offer transient-local durability too, e.g.
``ros2 topic pub --once --qos-durability transient_local --qos-reliability
reliable /dlc_controller/trajectory trajectory_msgs/msg/MultiDOFJointTrajectory
...``; a volatile publisher does not match a transient-local subscription.
Measurements use the sensor-data profile (best effort, shallow), as the UR
driver's broadcasters do.
"""

from rclpy.qos import (DurabilityPolicy, HistoryPolicy, qos_profile_sensor_data, QoSProfile,
                       ReliabilityPolicy)

#: Desired trajectory, publisher side (latched, only the latest message).
TRAJECTORY_PUB_QOS = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                                reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: Desired trajectory, subscriber side.
TRAJECTORY_SUB_QOS = QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST,
                                reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: Joint states and the measured pose.
SENSOR_QOS = qos_profile_sensor_data
#: Commands and controller outputs (reliable, volatile, like ros2_control).
COMMAND_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)
