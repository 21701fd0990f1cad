"""
QoS profiles of the dlc_ros topics (DESIGN.md section 2, docs/interface.md).

The controller's trajectory subscription is RELIABLE + VOLATILE, depth 10, as
ros2_controllers' JointTrajectoryController subscribes: every publisher
matches it, a plain ``create_publisher(MultiDOFJointTrajectory, topic, 10)``
and ``ros2 topic pub`` included.  A volatile subscription receives only what
is published after it matched, so senders wait for the match
(``publisher.get_subscription_count()``) before publishing once.  For latched
plans the controller parameter ``trajectory_durability: transient_local``
makes the subscription TRANSIENT_LOCAL (it then gets the last message of a
transient-local publisher that started before it, but a volatile publisher
no longer matches it).  The package's own publishers (``trajectory`` node,
``experiment``) offer RELIABLE + TRANSIENT_LOCAL depth 1, which matches both.

Incompatible-QoS events of a subscription are handled by the node itself
(:func:`incompatible_qos_callbacks`): logged naming the policy and counted.
Measurements use the sensor-data profile (best effort, shallow), as the UR
driver's broadcasters do.
"""

from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, qos_profile_sensor_data, QoSPolicyKind,
                       QoSProfile, ReliabilityPolicy)

#: Desired trajectory, publisher side (latched, only the latest message).
TRAJECTORY_PUB_QOS = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                                reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: Desired trajectory, subscriber side (the default, ``trajectory_durability: volatile``).
TRAJECTORY_SUB_QOS = QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST,
                                reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.VOLATILE)
#: Values of the controller parameter ``trajectory_durability``.
DURABILITIES = ('volatile', 'transient_local')
#: Joint states and the measured pose.
SENSOR_QOS = qos_profile_sensor_data
#: History of the reliable publishers (controller outputs, simulator states): a reliable
#: KEEP_LAST writer drops what a slow reader has not acknowledged beyond this depth, so
#: with 10 a recorder on a loaded machine lost messages (issue 17: two lockstep runs
#: recorded 19749 vs 19750 learning states).  Depth is not part of QoS matching, and a
#: KEEP_LAST writer never blocks.
OUTPUT_DEPTH = 1000
#: Commands and controller outputs (reliable, volatile, like ros2_control).
COMMAND_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)
#: Per-step streams, publisher side (the simulator's states, the controller's commands and
#: outputs; contract QoS class 'output'): COMMAND_QOS with the deep history (markers,
#: large messages at a low rate, keep COMMAND_QOS).
OUTPUT_QOS = QoSProfile(depth=OUTPUT_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)


def trajectory_sub_qos(durability='volatile'):
    """Return the trajectory subscription QoS for ``durability`` (one of DURABILITIES)."""
    if durability not in DURABILITIES:
        raise ValueError(f'trajectory_durability must be one of {DURABILITIES}, '
                         f'got {durability!r}')
    policy = (DurabilityPolicy.TRANSIENT_LOCAL if durability == 'transient_local'
              else DurabilityPolicy.VOLATILE)
    return QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.RELIABLE, durability=policy)


def describe(qos):
    """Return a short text of a profile's reliability, durability and depth."""
    return f'{qos.reliability.name} + {qos.durability.name}, depth {qos.depth}'


def policy_name(kind):
    """Return the name of a QoSPolicyKind (or its number if unknown)."""
    try:
        return QoSPolicyKind(kind).name
    except ValueError:
        return str(kind)


def incompatible_qos_callbacks(node, topic, qos, report):
    """
    Return SubscriptionEventCallbacks that log and report incompatible-QoS events.

    ``report(policy, text, count)`` is called once per event with the number
    of new incompatible publishers (e.g. to count them on /diagnostics); the
    log names the topic, the policy and what this subscription requests,
    instead of rclpy's generic warning.
    """
    def on_incompatible(info):
        policy = policy_name(info.last_policy_kind)
        text = (f'a publisher on {topic} offers QoS incompatible with this subscription '
                f'({describe(qos)}): policy {policy}, {info.total_count} publisher(s) so far; '
                'its messages are not received')
        node.get_logger().warning(text)
        report(policy, text, max(1, info.total_count_change))
    return SubscriptionEventCallbacks(incompatible_qos=on_incompatible)
