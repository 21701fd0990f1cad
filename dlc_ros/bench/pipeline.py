"""
Pipeline suite: the ROS 2 nodes as deployed (child processes), measured from outside.

Processes: ``sim`` (sim_bridge.sim_node), ``controller``
(dlc_ros.nodes.controller_node, tracking variant, pre-trained weights),
``trajectory`` (the paper's lemniscate from home) and, for the "with
recording" case, ``recorder`` (all topics to an MCAP in a temp dir).  A
probe node in this process subscribes ``/joint_states`` and
``/forward_velocity_controller/commands`` and timestamps every arrival
(time.perf_counter).

- lockstep real-time factor: simulated time over wall time in a window
  after warm-up, with and without the recorder; the probe reads it from the
  simulator's ``/diagnostics`` (sim_time, every 0.5 s of wall time), not
  from every joint state: a deployed lockstep loop has no reader besides
  the controller (and the recorder), and a probe reading every state and
  command costs the simulator and the controller a DDS write to one more
  process per step, and its own process CPU on the same cores
  (``Settings.probe_states`` measures it the old way);
- CPU time per simulator step of every process (controller, sim,
  trajectory, recorder) over the same window, from /proc: what each lever
  saves, much less disturbed by other jobs than the latency;
- realtime mode at 500 Hz: joint-state-to-command latency, the arrival of
  each command minus the arrival of the newest joint state before it (both
  seen by the probe, so transport to the probe cancels to first order),
  median and p99, plus the fraction of states left without a command.

Every figure comes with the load average (os.getloadavg) at the end of its
session, and the suite first measures the rclpy floor, a two-process
JointState ping-pong (dlc_ros.bench.pingpong), to read the latency against.
Options (``Settings``): the executor of every process (``--executor``),
the controller's ``diagnostics_decimation``, the simulator's
``joint_state_last``, the recorder's scheduling class (``other`` by
default, as the executable), a scheduling class for the controller and the
simulator (``loop_scheduling``, e.g. ``fifo:50``: what a real-time setup
does), a CPU hog (one busy process per core) and cProfile
of the controller and simulator processes (``profile_dir``).

Figures only; the ROS domain is the caller's ROS_DOMAIN_ID or a free one.
"""

import dataclasses
import multiprocessing
import os
import pstats
import shutil
import struct
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np

from dlc_ros import contract
from dlc_ros.bench.metrics import timing_figures
from dlc_ros.bench.pretrained import pretrained_weights
from dlc_ros.bench.procfs import cpu_seconds
from dlc_ros.core.config import ControllerConfig
from dlc_ros.recording.tap import tapped_topics
from dlc_ros.ros.domain import ros_domain
from dlc_ros.ros import scheduling
from dlc_ros.ros.executors import DEFAULT_EXECUTOR, make_executor
from dlc_ros.trajectory import shapes


_STAMP = struct.Struct('<iI')
#: s a recorder merging tap spools gets to stop
MERGE_TIMEOUT = 600.0


def available():
    """Return '' if the nodes import, else the reason the suite is skipped."""
    try:
        import rclpy  # noqa: F401
        import dlc_ros.nodes.controller_node  # noqa: F401
        import dlc_ros.nodes.trajectory_node  # noqa: F401
        import dlc_ros.recording.recorder_node  # noqa: F401
        import sim_bridge.sim_node  # noqa: F401
    except Exception as exc:  # noqa: B902 - any import failure means: not available
        return f'{type(exc).__name__}: {exc}'
    return ''


@dataclasses.dataclass
class Settings:
    """What a pipeline run varies (the levers of docs/realtime.md)."""

    executor: str = DEFAULT_EXECUTOR  # rclpy executor of every process
    diagnostics_decimation: int = 1   # controller: diagnostic topics every N-th step
    joint_state_last: bool = True     # sim: joint state published after pose / jacobian
    hog: bool = False                 # one busy process per core during the run
    profile_dir: str = ''             # cProfile the controller and sim into this folder
    recorder_scheduling: str = 'other'  # recorder --scheduling (dlc_ros.ros.scheduling)
    loop_scheduling: str = ''         # controller + sim class, e.g. 'fifo:50' ('' = inherited)
    tap_session: bool = True          # also lockstep + recording with in-process taps
    probe_states: bool = False        # lockstep: the probe also reads every state and command


def _start(module, *args, ros=(), profile='', log_dir=None):
    cmd = [sys.executable, *(['-m', 'cProfile', '-o', profile] if profile else []),
           '-m', module, *args]
    if ros:
        cmd += ['--ros-args', *[a for kv in ros for a in ('-p', kv)]]
    err = subprocess.DEVNULL
    if log_dir:
        err = open(os.path.join(log_dir, module.rsplit('.', 1)[-1] + '.log'), 'w')
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err)
    proc.log = getattr(err, 'name', '')
    return proc


def _tail(path, n=5):
    try:
        with open(path) as f:
            return ' | '.join(f.read().splitlines()[-n:])
    except OSError:
        return ''


class _Probe:
    """
    Arrival times of joint states (with stamps) and commands, and the simulator's sim_time.

    ``states`` False: only ``/diagnostics`` (the simulator's sim_time, the
    controller's trajectory_active): what a lockstep session needs, without
    a reader of every per-step message.
    """

    def __init__(self, ctx, states=True):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from dlc_ros.ros import topics
        self.node = rclpy.create_node('dlc_benchmark_probe', context=ctx)
        self.states, self.commands = [], []
        self.sim_times = []  # (arrival, sim_time s) of the simulator's /diagnostics
        self.tracking = False
        if states:  # raw: the probe's CPU shares the two cores with the loop it measures
            sensor = topics.profile('sensor')
            topics.subscription(self.node, contract.JOINT_STATES, self._on_state, sensor,
                                raw=True)
            topics.subscription(self.node, contract.COMMANDS, self._on_command, sensor,
                                raw=True)
        self.node.create_subscription(DiagnosticArray, str(contract.DIAGNOSTICS),
                                      self._on_diagnostics, 50)

    def _on_state(self, data):
        sec, nanosec = _STAMP.unpack_from(data, 4)  # the header's stamp (CDR, little endian)
        self.states.append((time.perf_counter(), sec + nanosec * 1e-9))

    def _on_command(self, data):
        self.commands.append(time.perf_counter())
        if not self.tracking:
            from dlc_ros.ros.cdr import CdrError, float64_multi_array_values
            try:
                moving = any(float64_multi_array_values(data))
            except CdrError:
                moving = False
            self.tracking = moving  # the trajectory arrived: the steady state starts

    def _on_diagnostics(self, msg):
        from dlc_ros.ros.diagnostics import find_value
        now = time.perf_counter()
        for st in msg.status:
            values = {kv.key: kv.value for kv in st.values}
            if st.name.startswith('sim'):
                t = find_value(values, 'sim_time')
                if t is not None:
                    self.sim_times.append((now, float(t)))
            elif st.name.startswith('dlc_controller') and \
                    values.get('trajectory_active') == 'True':
                self.tracking = True  # the trajectory arrived: the steady state starts


def _session(mode, record, seconds, warmup, weights, rate, settings, startup_timeout=60.0,
             tap=False):
    """
    Run one pipeline session; return (states, commands, cpu, recorded, rtf, wakeups).

    states and commands: what the probe saw (empty in lockstep unless
    ``settings.probe_states``); cpu: {process: CPU us per simulator step};
    recorded: :func:`_recorded` (with ``record``); rtf: simulated over wall
    time (from the simulator's sim_time, or the joint states when probed);
    wakeups: {process: voluntary context switches per simulator step}.

    With ``settings.loop_scheduling`` the whole session runs in that class:
    the probe (its thread and DDS threads: a probe left behind a real-time
    controller would see the state and the command together) and every node
    but the recorder, which sets its own ``--scheduling``.

    ``tap``: with ``record``, the controller and the simulator record their
    per-step topics in-process (record_tap) and the recorder merges them.
    """
    with scheduling.within(settings.loop_scheduling):
        return _session_in_class(mode, record, seconds, warmup, weights, rate, settings,
                                 startup_timeout, tap)


def _session_in_class(mode, record, seconds, warmup, weights, rate, settings,
                      startup_timeout, tap):
    import rclpy
    from rclpy.context import Context
    home = [float(v) for v in shapes.PAPER_HOME_POSITION]
    procs = []
    tmp = tempfile.mkdtemp(prefix='dlc_bench_')
    with ros_domain() as did:
        ctx = Context()
        rclpy.init(context=ctx, domain_id=did)
        stop = threading.Event()
        spin = None
        try:
            probe = _Probe(ctx, states=mode == 'realtime' or settings.probe_states)
            executor = make_executor(settings.executor, context=ctx)
            executor.add_node(probe.node)
            spin = threading.Thread(target=_spin, args=(executor, stop), daemon=True)
            spin.start()
            ex = ('--executor', settings.executor)
            prof = settings.profile_dir
            tag = f'{mode}{"_recording" if record else ""}'
            tap = record and tap
            tap_files = {k: os.path.join(tmp, f'{k}.tap') for k in ('controller', 'sim')}
            if record:
                # under the EventsExecutor the recorder's spin_once failed ('SystemError:
                # null argument to internal routine'): it keeps its default executor then
                rec_ex = () if settings.executor == 'events' else ex
                taps = ()
                if tap:  # the per-step topics recorded in-process
                    taps = ('--tapped', *tapped_topics(), '--merge', tap_files['controller'],
                            tap_files['sim'])
                procs.append(_start('dlc_ros.recording.recorder_node', '--output',
                                    os.path.join(tmp, 'run.mcap'), *rec_ex, '--scheduling',
                                    settings.recorder_scheduling, *taps, log_dir=tmp))
            procs.append(_start('dlc_ros.nodes.controller_node', *ex, log_dir=tmp, ros=(
                f'weights_file:={weights}', 'variant:=tracking', 'kp_initial:=10.0',
                'kp_final:=10.0', f'diagnostics_decimation:={settings.diagnostics_decimation}',
                *([f'record_tap:={tap_files["controller"]}'] if tap else [])),
                profile=os.path.join(prof, f'controller_{tag}.prof') if prof else ''))
            procs.append(_start('sim_bridge.sim_node', *ex, log_dir=tmp, ros=(
                f'mode:={mode}', f'publish_rate:={float(rate)}',
                f'joint_state_last:={str(settings.joint_state_last).lower()}',
                *([f'record_tap:={tap_files["sim"]}'] if tap else [])),
                profile=os.path.join(prof, f'sim_{tag}.prof') if prof else ''))
            # published once the controller (and the recorder) subscribed: the
            # controller's subscription is volatile
            procs.append(_start('dlc_ros.nodes.trajectory_node', log_dir=tmp, ros=(
                'kind:=lemniscate', 'laps:=10', 'use_start_position:=true',
                f'start_position:={home}', 'start_duration:=8.0',
                f'min_subscribers:={2 if record else 1}')))
            deadline = time.monotonic() + startup_timeout
            # the window starts after the trajectory arrived (a motion command): its
            # 2501-point message costs the controller ~0.5 s, not a steady-state figure
            while not probe.tracking:
                if time.monotonic() > deadline:
                    raise RuntimeError('the pipeline did not start (no motion command)')
                dead = [p for p in procs if p.poll() is not None]
                if dead:
                    raise RuntimeError(f'{dead[0].log} exited '
                                       f'{dead[0].returncode} during start-up: '
                                       f'{_tail(dead[0].log)}')
                time.sleep(0.05)
            time.sleep(warmup)
            t0, cpu0, wake0 = time.perf_counter(), _cpu_times(procs), _wakeups(procs)
            time.sleep(seconds)
            t1, cpu1, wake1 = time.perf_counter(), _cpu_times(procs), _wakeups(procs)
        finally:
            stop.set()
            if spin is not None:
                spin.join(timeout=5.0)
            for p in reversed(procs):
                p.send_signal(2)     # SIGINT: a clean exit, so cProfile writes its file
            for p in procs:
                try:
                    # the recorder copies the taps' spools into its MCAP at its stop: a
                    # 60 s window at a real-time factor of 3 spools about a million messages
                    p.wait(timeout=MERGE_TIMEOUT if tap and p is procs[0] else 30.0)
                except subprocess.TimeoutExpired:
                    p.kill()
            rclpy.try_shutdown(context=ctx)
    states = [s for s in probe.states if t0 <= s[0] <= t1]
    commands = [c for c in probe.commands if t0 <= c <= t1]
    if states:
        rtf, span = _rtf(states), _stamp_span(states)
        steps = _sim_steps(states)
    else:  # lockstep without a probe of every state: the simulator's sim_time
        window = [st for st in probe.sim_times if t0 <= st[0] <= t1]
        rtf, span = _rtf(window), _time_span(window)
        steps = int(round(rtf * (t1 - t0) * rate)) if rtf else 0
    cpu = {name: (cpu1[name] - cpu0[name]) / steps * 1e6 for name in cpu0 if steps} \
        if cpu0 and cpu1 else {}
    wakes = {name: (wake1[name] - wake0[name]) / steps for name in wake0
             if steps and name in wake1}
    recorded = _recorded(os.path.join(tmp, 'run.mcap'), span, rate) if record else None
    # the recording and the spools (~100 MB a minute with taps); a failed session keeps
    # its folder for the logs
    shutil.rmtree(tmp, ignore_errors=True)
    return states, commands, cpu, recorded, rtf, wakes


def _stamp_span(states):
    """Return (first, last) joint-state stamp (s) of the window's states, or None."""
    if len(states) < 2:
        return None
    stamps = [s[1] for s in states]
    return min(stamps), max(stamps)


def _time_span(sim_times):
    """Return (first, last) simulated time (s) of [(wall, sim time)], or None."""
    if len(sim_times) < 2:
        return None
    return min(t for _, t in sim_times), max(t for _, t in sim_times)


def _recorded(path, span, rate):
    """
    Return (joint states recorded, simulator steps) of the window, or None if unreadable.

    The figures of a recording session count only if the recording kept up:
    a recorder starved of CPU falls more than its 1000-message history behind
    and loses messages.  ``span`` is the (first, last) simulated time (s) of
    the window; every step in it publishes one joint state.
    """
    from dlc_ros.recording.msgdefs import cdr_header_stamp_ns
    from dlc_ros.recording.reader import iter_messages, NotMcapError
    if span is None:
        return None
    # the times are float seconds: half a period of slack at both ends
    half = int(5e8 / rate)
    first = round(span[0] * 1e9) - half
    last = round(span[1] * 1e9) + half
    try:
        stamps = {cdr_header_stamp_ns(m.data)
                  for m in iter_messages(path, topics=[str(contract.JOINT_STATES)])}
    except NotMcapError:
        return None
    stamps = {t for t in stamps if t is not None and first <= t <= last}
    return len(stamps), int(round((span[1] - span[0]) * rate)) + 1


def _name(p):
    return os.path.basename(p.log)[:-4] if p.log else str(p.pid)


def _cpu_times(procs):
    """
    Return {process name: CPU seconds used so far} (Linux /proc; {} elsewhere).

    ``probe``: this process (the probe's executor and DDS threads; the main
    thread only sleeps meanwhile).
    """
    out = {}
    for p in procs:
        seconds = cpu_seconds(p.pid)
        if seconds is None:
            return {}
        out[_name(p)] = seconds
    out['probe'] = time.process_time()
    return out


def _wakeups(procs):
    """
    Return {process name: voluntary context switches so far, every thread} ({} if unknown).

    A thread that blocks (waits for a message, a futex, a sleep) switches
    out voluntarily once per wait: per simulator step these count the
    wake-ups of each process (its executor, DDS receive and event threads),
    a figure the load of other jobs hardly moves.
    """
    out = {}
    for p in procs:
        total = 0
        try:
            for tid in os.listdir(f'/proc/{p.pid}/task'):
                with open(f'/proc/{p.pid}/task/{tid}/status') as f:
                    for line in f:
                        if line.startswith('voluntary_ctxt_switches'):
                            total += int(line.split()[1])
        except OSError:
            continue  # a thread ended meanwhile, or not Linux: that process unknown
        out[_name(p)] = total
    return out


def _sim_steps(states, dt=None):
    """Return the simulator steps in the window (from the joint-state stamps)."""
    if len(states) < 2:
        return 0
    stamps = sorted(s[1] for s in states)
    dt = dt or min(b - a for a, b in zip(stamps, stamps[1:]) if b > a)
    return int(round((stamps[-1] - stamps[0]) / dt))


def _spin(executor, stop):
    while not stop.is_set():
        executor.spin_once(timeout_sec=0.05)


def _rtf(samples):
    """Return simulated over wall time of [(wall, sim time)], None with fewer than 2."""
    if len(samples) < 2 or samples[-1][0] <= samples[0][0]:
        return None
    return (samples[-1][1] - samples[0][1]) / (samples[-1][0] - samples[0][0])


def _latency(states, commands):
    arrivals = np.array([s[0] for s in states])
    lat = []
    for c in commands:
        i = np.searchsorted(arrivals, c) - 1
        if i >= 0:
            lat.append(c - arrivals[i])
    return lat


def _unanswered(states, commands):
    """
    Return the fraction of states without a command (None without states).

    The controller sends one command per state it steps, so states minus
    commands in the window are the states it skipped (or whose command the
    probe did not get).
    """
    if len(states) < 2:
        return None
    return max(0, len(states) - len(commands)) / len(states)


def _burn(stop):
    while not stop.is_set():
        pass


class CpuHog:
    """One busy process per core while the block runs (the 'under load' case)."""

    def __enter__(self):
        ctx = multiprocessing.get_context('spawn')
        self._stop = ctx.Event()
        self._procs = [ctx.Process(target=_burn, args=(self._stop,), daemon=True)
                       for _ in range(os.cpu_count() or 1)]
        for p in self._procs:
            p.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        for p in self._procs:
            p.join(timeout=5.0)
            if p.is_alive():
                p.kill()


def profile_summary(path, top=12):
    """Return the top functions (own time) of a cProfile file as text lines."""
    import io
    buf = io.StringIO()
    stats = pstats.Stats(path, stream=buf)
    stats.sort_stats('tottime').print_stats(top)
    lines = [ln for ln in buf.getvalue().splitlines() if ln.strip()]
    return '\n'.join(lines[-(top + 1):])


def run(seconds=10.0, warmup=3.0, rate=500.0, log=print, settings=None, floor=True):
    """Return the pipeline figures (dict); raises RuntimeError if it cannot start."""
    settings = settings or Settings()
    for sched in (settings.recorder_scheduling, settings.loop_scheduling):
        if sched:
            scheduling.parse(sched)  # ValueError names a bad class
    if settings.profile_dir:
        os.makedirs(settings.profile_dir, exist_ok=True)
    weights = pretrained_weights(ControllerConfig.tracking(), log=log)
    out = {'settings': dataclasses.asdict(settings)}
    hog = CpuHog() if settings.hog else None
    if hog:
        hog.__enter__()
    try:
        if floor:
            from dlc_ros.bench import pingpong
            with scheduling.within(settings.loop_scheduling):  # the floor in the same class
                out['pingpong'] = pp = pingpong.run(settings.executor,
                                                    pings=int(rate * seconds))
            log(f'  rclpy ping-pong ({settings.executor}): round trip median '
                f'{pp.get("median_us", float("nan")):.0f} us, p99 '
                f'{pp.get("p99_us", float("nan")):.0f} us; CPU per round trip '
                f'{_cpu_text(pp.get("cpu_us_per_rtt") or {})}; load {_load()}')
        cases = [(False, False, 'lockstep_rtf', 'without recording'),
                 (True, False, 'lockstep_rtf_recording', 'with recording')]
        if settings.tap_session:
            cases.append((True, True, 'lockstep_rtf_recording_tap',
                          'with recording, in-process taps'))
        for record, tap, key, label in cases:
            if record and not tap and _starves_recorder(settings):
                out[key] = None
                out[key + '_skipped'] = STARVED_RECORDER
                log(f'  lockstep {label}: skipped: {STARVED_RECORDER}')
                continue
            _, _, cpu, recorded, rtf, wakes = _session('lockstep', record, seconds, warmup,
                                                       weights, rate, settings, tap=tap)
            out[key] = rtf
            out[key + '_loadavg'] = list(os.getloadavg())
            out[key + '_cpu_us_per_step'] = cpu
            out[key + '_wakeups_per_step'] = wakes
            if record:
                out[key + '_recorded'] = recorded
            log(f'  lockstep {label}: real-time factor {_fmt(out[key])}; CPU per step '
                f'{_cpu_text(cpu)}; wake-ups per step {_wake_text(wakes)}; load {_load()}'
                + (f'; recorded {recorded_text(recorded)}' if record else ''))
        states, commands, cpu, _, _, wakes = _session('realtime', False, seconds, warmup,
                                                      weights, rate, settings)
        out['realtime_cpu_us_per_step'] = cpu
        out['realtime_wakeups_per_step'] = wakes
    finally:
        if hog:
            hog.__exit__(None, None, None)
    lat = _latency(states, commands)
    out['realtime_rate_hz'] = (len(states) - 1) / (states[-1][0] - states[0][0]) \
        if len(states) > 1 else None
    out['latency'] = timing_figures(lat) if lat else None
    out['states_without_command'] = _unanswered(states, commands)
    out['realtime_loadavg'] = list(os.getloadavg())
    if out['latency']:
        log(f'  realtime {rate:g} Hz: joint state -> command latency median '
            f'{out["latency"]["median_us"]:.0f} us, p99 {out["latency"]["p99_us"]:.0f} us, '
            f'{100 * (out["states_without_command"] or 0):.1f} % states without a command; '
            f'CPU per step {_cpu_text(cpu)}; wake-ups per step {_wake_text(wakes)}; '
            f'load {_load()}')
    return out


STARVED_RECORDER = ('a lockstep loop in a real-time class never idles, so it takes both '
                    'cores from a recorder outside that class (17 Dec 10:44: the session '
                    'did not end in 13 min, controller and simulator at 93 % of a core '
                    'each); record with in-process taps (the next session) or give the '
                    'recorder the same class (--recorder-scheduling)')


def _starves_recorder(settings):
    """Return True when the loop runs real-time (fifo) and the recorder does not."""
    def real_time(text):
        return bool(text) and scheduling.parse(text)[0] == 'fifo'
    return real_time(settings.loop_scheduling) and not real_time(settings.recorder_scheduling)


def recorded_text(recorded):
    """Return 'n of m joint states' of a recording session (or 'unreadable')."""
    if not recorded:
        return 'unreadable'
    n, m = recorded
    return f'{n} of {m} joint states' + ('' if n >= m else f' ({m - n} LOST)')


def _fmt(v):
    return 'n/a' if v is None else f'{v:.2f}'


def _cpu_text(cpu):
    return ', '.join(f'{k} {v:.0f} us' for k, v in cpu.items()) or 'n/a'


def _wake_text(wakes):
    return ', '.join(f'{k} {v:.2f}' for k, v in wakes.items()) or 'n/a'


def _load():
    return ', '.join(f'{v:.2f}' for v in os.getloadavg())
