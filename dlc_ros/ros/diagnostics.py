"""
Status bookkeeping for a node's ``/diagnostics`` entry (DESIGN.md section 2).

:class:`StatusBoard` keeps the current status (a
:class:`dlc_ros.contract.Status` code, or a bare level OK/WARN/ERROR, with
its reason), the
worst event since the last publish (so a single rejected message between two
~2 Hz publishes still shows up), named counters and free key/values, and
renders them as a ``diagnostic_msgs/DiagnosticArray``.  Thread-safe.
"""

import threading

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from dlc_ros.contract import Level, Status

#: contract.Level, mapped to DiagnosticStatus levels (bytes).
LEVELS = {Level.OK: DiagnosticStatus.OK, Level.WARN: DiagnosticStatus.WARN,
          Level.ERROR: DiagnosticStatus.ERROR}


def unit_key(name, unit):
    """
    Return the /diagnostics key of a value with a unit: ``name [unit]``.

    Every key with a physical value carries its unit this way (docs/interface.md);
    counters, flags, text and dimensionless values have the bare name.
    """
    return f'{name} [{unit}]' if unit else name


def find_value(values, name, default=None):
    """Return the value of ``name`` in {key: value}, whatever unit its key carries."""
    if name in values:
        return values[name]
    prefix = name + ' ['
    for key, value in values.items():
        if key.startswith(prefix) and key.endswith(']'):
            return value
    return default


def resolve(status, reason=None):
    """
    Return (Level, reason, Status code) of a status given as a code or a level.

    A :class:`Status` code brings its level (and its text when ``reason`` is
    empty); a bare level ('OK'|'WARN'|'ERROR', a core step's status) maps to
    the step codes (:meth:`Status.of_step`).
    """
    code = status if isinstance(status, Status) else Status.of_step(Level(status))
    return code.level, reason or code.text, code


class StatusBoard:
    """The status of one node, as its ``/diagnostics`` entry reports it."""

    def __init__(self, name, hardware_id):
        self.name = name
        self.hardware_id = hardware_id
        self._lock = threading.Lock()
        self._status = (Level.OK, Status.STARTING.text)
        self._code = Status.STARTING
        self._worst = None
        self._last_set = None
        self._counters = {}
        self._values = {}

    def set(self, status, reason=None):
        """Set the current status (a Status code or a level) and its reason."""
        with self._lock:
            if (status, reason) == self._last_set:
                # the same status again (every control step): nothing changes, as the
                # report shows the worse of the current status and the worst event anyway
                return
            level, text, code = resolve(status, reason)
            self._status = (level, text)
            self._code = code
            self._note(level, text)
            self._last_set = (status, reason)

    def event(self, status, reason=None, counter=None):
        """Record a transient event, such as a rejected message, keeping the status."""
        status, reason, _ = resolve(status, reason)
        with self._lock:
            self._note(status, reason)
            if counter:
                self._counters[counter] = self._counters.get(counter, 0) + 1
            self._values['last_event'] = f'{status}: {reason}'

    def _note(self, status, reason):
        if self._worst is None or LEVELS[status] > LEVELS[self._worst[0]]:
            self._worst = (status, reason)

    def count(self, counter, n=1):
        """Increase ``counter`` by ``n``."""
        with self._lock:
            self._counters[counter] = self._counters.get(counter, 0) + n

    def counter(self, counter):
        """Return the value of ``counter`` (0 if never counted)."""
        with self._lock:
            return self._counters.get(counter, 0)

    def put(self, key, value):
        """Set a free key/value shown in the diagnostics entry."""
        with self._lock:
            self._values[key] = value

    def value(self, key, default=None):
        """Return the free value ``key`` (e.g. 'last_event'), or ``default``."""
        with self._lock:
            return self._values.get(key, default)

    @property
    def status(self):
        """Return the current (status, reason)."""
        with self._lock:
            return self._status

    def render(self, stamp):
        """
        Return a DiagnosticArray for ``stamp`` and start a new reporting period.

        The level is the worse of the current status and the worst event since
        the last render; the message is that one's reason.
        """
        with self._lock:
            cur = self._status
            worst = self._worst if self._worst else cur
            shown = worst if LEVELS[worst[0]] > LEVELS[cur[0]] else cur
            self._worst = None
            values = [KeyValue(key='status', value=str(cur[0])),
                      KeyValue(key='status_code', value=self._code.name),
                      KeyValue(key='reason', value=cur[1])]
            values += [KeyValue(key=k, value=str(v)) for k, v in sorted(self._values.items())]
            values += [KeyValue(key=k, value=str(v)) for k, v in sorted(self._counters.items())]
        st = DiagnosticStatus(level=LEVELS[shown[0]], name=self.name, message=shown[1],
                              hardware_id=self.hardware_id, values=values)
        arr = DiagnosticArray()
        arr.header.stamp = stamp
        arr.status = [st]
        return arr
