<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>dlc_ros</name>
  <version>0.1.0</version>
  <description>
    Lyapunov-based deep learning kinematic control for robots with unknown
    Jacobian (Matsuno and Cheah): an online-learned modular deep Jacobian
    controller, a MuJoCo UR5e simulator node, MCAP recording, replay and
    reports.
  </description>
  <maintainer email="maintainers@dlc-ros.org">dlc_ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- pip-only (no rosdep key): mujoco, mcap, mcap-ros2-support;
       see requirements/python.txt -->
  <!-- optional, not declared: numba (pip, requirements/python.txt) compiles the
       core step (parameter core_kernel); without it the numpy step runs -->

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
