"""
Load a run's MCAP into numpy arrays for the report (no rclpy here).

Messages are decoded with ``mcap-ros2-support`` from the schema text stored
in the file, so the report runs without ROS.  The file is read in order with
:func:`dlc_ros.recording.reader.iter_messages`, so a truncated recording is
reported up to its last complete chunk.  Times are the message header stamps
in seconds (the controller's clock: sim time under ``use_sim_time``); a zero
stamp falls back to the MCAP log time.  The learning state is read from
``learning_state_stamped`` (header stamp, name[i] <-> position[i]) when the
file has it; ``learning_state`` (no header: timed by log time, which is wall
time for a recorder without ``use_sim_time``) only for older recordings.
The joint velocity commands (``/forward_velocity_controller/commands``, no
header) are put on the controller clock through the tracking errors the
same step publishes: their log time is mapped to a stamp by interpolating
the tracking errors' (log time, stamp) pairs.
"""

from dataclasses import dataclass, field

from mcap_ros2.decoder import DecoderFactory
import numpy as np

from dlc_ros import contract
from dlc_ros.recording.reader import iter_messages, Recording

TRACKING = contract.TRACKING_ERROR
DESIRED = contract.DESIRED
ACTUAL = contract.POSE
LEARNING = contract.LEARNING_STATE
LEARNING_STAMPED = contract.LEARNING_STATE_STAMPED
ESTIMATED_RE = contract.ESTIMATED_ERROR_RE
COMMANDS = contract.COMMANDS.name
METADATA_NAME = 'dlc_ros'


@dataclass
class Series:
    """Samples of one vector topic: times (N,) s and values (N, 3)."""

    t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    v: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    def __len__(self):
        return len(self.t)


@dataclass
class RunData:
    """Everything the report needs from one recording."""

    path: str
    tracking: Series
    desired: Series
    actual: Series
    estimated: dict  # module index l (int) -> Series
    learning: dict  # label -> (t (N,), value (N,))
    metadata: dict  # merged 'dlc_ros' metadata record(s), str -> str
    counts: dict  # topic -> messages read
    complete: bool
    error: str
    #: joint velocity commands: times (K,) s on the controller clock, values (K, n) rad/s
    commands: tuple = (np.zeros(0), np.zeros((0, 0)))


def learning_labels(layout, size):
    """
    Name each element of a labelled Float64MultiArray.

    One dimension per field (sizes summing to ``size``): a field of size 1 is
    called by its label, a larger one ``label_0 .. label_k``.  A single
    dimension whose label holds ``size`` comma-separated names is split.
    Anything else gives ``None`` (no labels).
    """
    dims = list(layout.dim)
    if len(dims) == 1 and dims[0].label.count(',') == size - 1 and size > 1:
        return [s.strip() for s in dims[0].label.split(',')]
    if not dims or sum(int(d.size) for d in dims) != size:
        return None
    names = []
    for dim in dims:
        if int(dim.size) == 1:
            names.append(dim.label)
        else:
            names.extend(f'{dim.label}_{i}' for i in range(int(dim.size)))
    return names


def _stamp(msg, log_time):
    stamp = msg.header.stamp
    if stamp.sec or stamp.nanosec:
        return stamp.sec + stamp.nanosec * 1e-9
    return log_time * 1e-9


def _series(rows):
    if not rows:
        return Series()
    arr = np.asarray(rows, dtype=float)
    order = np.argsort(arr[:, 0], kind='stable')
    arr = arr[order]
    return Series(arr[:, 0], arr[:, 1:4])


def load_run(path, progress=None):
    """Read ``path`` and return a :class:`RunData` (raises NotMcapError for non-MCAP)."""
    rec = Recording(path=str(path))
    factory = DecoderFactory()
    decoders = {}
    rows = {TRACKING: [], DESIRED: [], ACTUAL: []}
    est_rows = {}
    learning = {LEARNING: {}, LEARNING_STAMPED: {}}
    counts = {}
    tracking_log, commands = [], []
    for raw in iter_messages(path, progress=progress, recording=rec):
        counts[raw.topic] = counts.get(raw.topic, 0) + 1
        match = ESTIMATED_RE.match(raw.topic)
        if (raw.topic not in rows and raw.topic not in learning and match is None
                and raw.topic != COMMANDS):
            continue
        decode = decoders.get(raw.channel_id)
        if decode is None:
            channel = rec.channels[raw.channel_id]
            decode = factory.decoder_for(channel.message_encoding,
                                         rec.schemas.get(channel.schema_id))
            decoders[raw.channel_id] = decode
        msg = decode(raw.data)
        t = _stamp(msg, raw.log_time) if hasattr(msg, 'header') else raw.log_time * 1e-9
        if raw.topic == COMMANDS:
            commands.append((raw.log_time, tuple(float(v) for v in msg.data)))
        elif raw.topic == LEARNING:
            labels = learning_labels(msg.layout, len(msg.data))
            for label, value in zip(labels or (), msg.data):
                learning[LEARNING].setdefault(label, []).append((t, float(value)))
        elif raw.topic == LEARNING_STAMPED:
            for label, value in zip(msg.name, msg.position):
                learning[LEARNING_STAMPED].setdefault(label, []).append((t, float(value)))
        elif raw.topic == ACTUAL:
            p = msg.pose.position
            rows[ACTUAL].append((t, p.x, p.y, p.z))
        elif raw.topic == DESIRED:
            p = msg.point
            rows[DESIRED].append((t, p.x, p.y, p.z))
        else:
            v = msg.vector
            target = rows[TRACKING] if match is None else est_rows.setdefault(
                int(match.group(1)), [])
            target.append((t, v.x, v.y, v.z))
            if match is None:
                tracking_log.append((raw.log_time, t))
    learning_arrays = {}
    for label, pairs in (learning[LEARNING_STAMPED] or learning[LEARNING]).items():
        arr = np.asarray(pairs, dtype=float)
        learning_arrays[label] = (arr[:, 0], arr[:, 1])
    return RunData(
        path=str(path), tracking=_series(rows[TRACKING]), desired=_series(rows[DESIRED]),
        actual=_series(rows[ACTUAL]),
        estimated={k: _series(v) for k, v in sorted(est_rows.items())},
        learning=learning_arrays, metadata=rec.metadata_dict(METADATA_NAME), counts=counts,
        complete=rec.complete, error=rec.error, commands=_commands(commands, tracking_log))


def _commands(commands, tracking_log):
    """Return (t (K,), values (K, n)) of the commands in log order, t on the stamp clock."""
    size = len(commands[-1][1]) if commands else 0
    commands = [c for c in commands if len(c[1]) == size]    # one layout (the arm's joints)
    if not commands:
        return np.zeros(0), np.zeros((0, 0))
    log = np.array([c[0] for c in commands], dtype=float)
    values = np.array([c[1] for c in commands], dtype=float)
    order = np.argsort(log, kind='stable')
    log, values = log[order], values[order]
    if len(tracking_log) >= 2:
        pairs = np.array(sorted(tracking_log), dtype=float)
        t = np.interp(log, pairs[:, 0], pairs[:, 1])
    else:
        t = log * 1e-9
    return t, values
