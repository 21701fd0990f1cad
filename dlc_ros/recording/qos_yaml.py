"""
QoS profiles as rosbag2 stores them in MCAP channel metadata.

``offered_qos_profiles`` is a YAML list, one entry per publisher seen when the
topic was subscribed, in rosbag2's bag-format version 9 layout (policy names
as the rmw short strings, durations as ``{sec, nsec}``)::

    - history: keep_last
      depth: 10
      reliability: reliable
      durability: volatile
      deadline:
        sec: 9223372036
        nsec: 854775807
      ...

The request/offer adaptation follows ``ros2 bag``: subscribe reliable
(transient_local) only if every publisher offers it; replay with the recorded
profile when all recorded publishers agree, else the default.
"""

from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy
from rclpy.qos import HistoryPolicy
from rclpy.qos import LivelinessPolicy
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
import yaml

INFINITE_NS = 2**63 - 1
DEFAULT_DEPTH = 10
_POLICIES = (
    ('history', HistoryPolicy),
    ('reliability', ReliabilityPolicy),
    ('durability', DurabilityPolicy),
    ('liveliness', LivelinessPolicy),
)
_DURATIONS = ('deadline', 'lifespan', 'liveliness_lease_duration')


def _short(policy):
    return 'unknown' if policy.name == 'UNKNOWN' else policy.short_key


def _duration_dict(duration):
    sec, nsec = divmod(int(duration.nanoseconds), 1_000_000_000)
    return {'sec': sec, 'nsec': nsec}


def profile_to_dict(qos):
    """Return one QoSProfile as rosbag2's (v9) YAML mapping, keys in its order."""
    return {
        'history': _short(qos.history),
        'depth': int(qos.depth),
        'reliability': _short(qos.reliability),
        'durability': _short(qos.durability),
        'deadline': _duration_dict(qos.deadline),
        'lifespan': _duration_dict(qos.lifespan),
        'liveliness': _short(qos.liveliness),
        'liveliness_lease_duration': _duration_dict(qos.liveliness_lease_duration),
        'avoid_ros_namespace_conventions': bool(qos.avoid_ros_namespace_conventions),
    }


def profiles_to_yaml(profiles):
    """Serialize a list of QoSProfile as the ``offered_qos_profiles`` string."""
    return yaml.safe_dump([profile_to_dict(p) for p in profiles], sort_keys=False,
                          default_flow_style=False)


def _policy(enum, value):
    if isinstance(value, int):
        return enum(value)
    if str(value).lower() == 'unknown':
        return enum.UNKNOWN
    return enum(enum.get_from_short_key(str(value)))


def _duration(value):
    ns = int(value.get('sec', 0)) * 1_000_000_000 + int(value.get('nsec', 0))
    # Infinite (and 0 = unspecified) are left to the rmw default.
    return None if ns in (0, INFINITE_NS) or ns >= INFINITE_NS else Duration(nanoseconds=ns)


def profiles_from_yaml(text):
    """Parse an ``offered_qos_profiles`` string (v9 strings or older integers)."""
    if not text:
        return []
    items = yaml.safe_load(text) or []
    out = []
    for item in items:
        qos = QoSProfile(depth=max(int(item.get('depth', 0)), 1))
        for key, enum in _POLICIES:
            if key in item:
                setattr(qos, key, _policy(enum, item[key]))
        for key in _DURATIONS:
            value = _duration(item.get(key, {}))
            if value is not None:
                setattr(qos, key, value)
        qos.avoid_ros_namespace_conventions = bool(
            item.get('avoid_ros_namespace_conventions', False))
        out.append(qos)
    return out


def adapt_request(offered, depth=1000):
    """Subscription QoS that connects to every offered publisher profile."""
    reliable = bool(offered) and all(
        p.reliability == ReliabilityPolicy.RELIABLE for p in offered)
    latched = bool(offered) and all(
        p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in offered)
    return QoSProfile(
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def adapt_offer(recorded, depth=DEFAULT_DEPTH):
    """Return the replay publisher QoS: the recorded one if all publishers agreed, else default."""
    keys = {(p.reliability, p.durability, p.liveliness) for p in recorded}
    qos = QoSProfile(depth=depth)
    if len(keys) == 1:
        reliability, durability, liveliness = keys.pop()
        if reliability not in (ReliabilityPolicy.UNKNOWN, ReliabilityPolicy.SYSTEM_DEFAULT):
            qos.reliability = reliability
        if durability not in (DurabilityPolicy.UNKNOWN, DurabilityPolicy.SYSTEM_DEFAULT):
            qos.durability = durability
        if liveliness not in (LivelinessPolicy.UNKNOWN, LivelinessPolicy.SYSTEM_DEFAULT):
            qos.liveliness = liveliness
    return qos
