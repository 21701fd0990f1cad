"""
Publishers and subscriptions of contract topics (:mod:`dlc_ros.contract`).

The contract declares each topic's type as ``pkg/msg/Type`` and its QoS as a
class name; this module turns both into the rclpy objects.
"""

import importlib

from dlc_ros.ros import qos as _qos

#: QoS class of the contract -> name of the profile in dlc_ros.ros.qos.
_PROFILES = {'command': 'COMMAND_QOS', 'output': 'OUTPUT_QOS', 'sensor': 'SENSOR_QOS',
             'trajectory_pub': 'TRAJECTORY_PUB_QOS', 'trajectory_sub': 'TRAJECTORY_SUB_QOS'}


def message_type(topic):
    """Return the message class of a contract topic (``pkg/msg/Type``)."""
    package, _, name = topic.msg_type.split('/')
    return getattr(importlib.import_module(f'{package}.msg'), name)


def profile(qos_class):
    """Return the rclpy QoSProfile of a contract QoS class."""
    return getattr(_qos, _PROFILES[qos_class])


def publisher(node, topic, qos=None, **kwargs):
    """Create a publisher of contract ``topic`` (its publisher QoS unless ``qos``)."""
    return node.create_publisher(message_type(topic), topic.name,
                                 qos or profile(topic.qos), **kwargs)


def subscription(node, topic, callback, qos=None, **kwargs):
    """Create a subscription of contract ``topic`` (its subscription QoS unless ``qos``)."""
    return node.create_subscription(message_type(topic), topic.name, callback,
                                    qos or profile(topic.sub_qos), **kwargs)
