"""
Publishers and subscriptions of contract topics (:mod:`dlc_ros.contract`).

The contract declares each topic's type as ``pkg/msg/Type`` and its QoS as a
class name; this module turns both into the rclpy objects.  The per-step
gate and write of the nodes go through :func:`subscription_counter` and
:func:`bytes_publisher`.
"""

import importlib

from rclpy.publisher import Publisher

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


def subscription_counter(pub):
    """
    Return a callable giving the matched subscriptions of ``pub`` (the per-step gate).

    For an rclpy Publisher, the bound C method of its handle: rclpy's own
    ``get_subscription_count`` wraps it in a Python ``with`` of the handle,
    about as much again per call, and the nodes ask before every per-step
    write (docs/realtime.md).  Anything else (a tapped publisher, a test's
    stand-in): its ``get_subscription_count``.
    """
    if isinstance(pub, Publisher):
        return pub.handle.get_subscription_count
    return pub.get_subscription_count


def bytes_publisher(pub):
    """
    Return a callable publishing serialized messages (bytes) on ``pub``.

    For an rclpy Publisher, its handle's ``publish_raw`` (what rclpy's
    ``publish`` calls for bytes, without its Python wrapper); otherwise
    ``pub.publish``.
    """
    if isinstance(pub, Publisher):
        return pub.handle.publish_raw
    return pub.publish
