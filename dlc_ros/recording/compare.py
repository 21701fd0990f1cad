"""
Compare two recordings message by message (lockstep determinism, issue 17).

::

    python -m dlc_ros.recording.compare A.mcap B.mcap [--topics /a /b ...]

For every topic the serialized payloads (CDR bytes) are compared: stamped
messages (a ``std_msgs/Header`` first) keyed by ``header.stamp`` (several
messages of one stamp in arrival order), unstamped ones (the velocity
commands) as a sequence in file order.  Prints one line per topic (counts,
equal or the first difference) and exits 0 only when every topic is
identical.
"""

import argparse
import sys

from dlc_ros import contract
from dlc_ros.recording.msgdefs import cdr_header_stamp_ns, starts_with_header
from dlc_ros.recording.reader import iter_messages, NotMcapError, Recording

#: What two lockstep runs of the experiment must share: every contract topic of a
#: two-module network but /diagnostics (wall-clock figures such as the real-time factor)
#: and the markers (large, for the eye).
DETERMINISTIC_TOPICS = tuple(
    t for t in (*contract.SIM_TOPICS, *contract.CONTROLLER_TOPICS, contract.estimated_error(1),
                contract.estimated_error(2), contract.TRAJECTORY)
    if t not in (contract.DIAGNOSTICS, contract.SIM_MARKERS, contract.CONTROLLER_MARKERS))


def payloads(path, topics):
    """Return {topic: list of (stamp ns or index, bytes)} of ``path`` in file order."""
    rec = Recording(path=str(path))
    out = {t: [] for t in topics}
    for raw in iter_messages(path, topics=topics, recording=rec):
        rows = out[raw.topic]
        stamped = _header_first(raw.type_name)
        stamp = cdr_header_stamp_ns(bytes(raw.data)) if stamped else None
        rows.append((len(rows) if stamp is None else stamp, bytes(raw.data)))
    return out


_HEADER_FIRST = {}


def _header_first(type_name):
    if type_name not in _HEADER_FIRST:
        _HEADER_FIRST[type_name] = bool(type_name) and starts_with_header(type_name)
    return _HEADER_FIRST[type_name]


def compare_topic(a, b):
    """
    Compare the (key, bytes) lists of one topic; return None when equal, else a reason.

    Rows are grouped by key (stamp or index) and compared group by group in
    key order, so arrival order between stamps does not matter.
    """
    ga, gb = _group(a), _group(b)
    if len(a) != len(b):
        only = sorted(set(ga) ^ set(gb))
        first = f'; first key in one only: {only[0]}' if only else ''
        return f'{len(a)} vs {len(b)} messages{first}'
    for key in sorted(set(ga) | set(gb)):
        if ga.get(key) != gb.get(key):
            return f'payload differs at key {key}'
    return None


def _group(rows):
    groups = {}
    for key, data in rows:
        groups.setdefault(key, []).append(data)
    return groups


def compare(path_a, path_b, topics=DETERMINISTIC_TOPICS):
    """Return {topic: (count a, count b, None or the first difference)}."""
    a, b = payloads(path_a, topics), payloads(path_b, topics)
    return {t: (len(a[t]), len(b[t]), compare_topic(a[t], b[t])) for t in topics}


def main(argv=None):
    """Print the per-topic comparison; exit 0 when every topic is identical."""
    p = argparse.ArgumentParser(prog='compare', description=__doc__.split('\n\n')[0])
    p.add_argument('a')
    p.add_argument('b')
    p.add_argument('--topics', nargs='+', default=list(DETERMINISTIC_TOPICS))
    args = p.parse_args(argv)
    try:
        result = compare(args.a, args.b, args.topics)
    except NotMcapError as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 1
    same = True
    for topic, (na, nb, diff) in result.items():
        same &= diff is None
        print(f'{topic}: {na} / {nb} messages: {"identical" if diff is None else diff}')
    return 0 if same else 1


if __name__ == '__main__':
    sys.exit(main())
