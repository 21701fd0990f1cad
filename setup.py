"""ament_python set-up for dlc_ros (ROS 2 Jazzy)."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'dlc_ros'

# Executables of DESIGN.md section 1, installed into lib/dlc_ros so that
# `ros2 run dlc_ros <name>` finds them.
console_scripts = [
    'sim = sim_bridge.sim_node:main',
    'controller = dlc_ros.nodes.controller_node:main',
    'trajectory = dlc_ros.nodes.trajectory_node:main',
    'recorder = dlc_ros.recording.recorder_node:main',
    'replay = dlc_ros.recording.replay_node:main',
    'report = dlc_ros.report.cli:main',
    'pretrain = dlc_ros.tools.pretrain_cli:main',
    'experiment = dlc_ros.tools.experiment:main',
    'benchmark = dlc_ros.tools.benchmark:main',
]

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages',
         ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml') + glob('config/*.xml')),
        ('share/' + package_name + '/docs', glob('docs/*.md') + ['docs/foxglove_layout.json']),
    ],
    # The ROS 2 Python packages (rclpy, message packages) come from the ROS
    # installation or from requirements/ros-wheels.txt, never from here.
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='dlc_ros maintainers',
    maintainer_email='maintainers@dlc-ros.org',
    description='Lyapunov-based deep learning Jacobian control for ROS 2',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={'console_scripts': console_scripts},
)
