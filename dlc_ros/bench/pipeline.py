"""
Pipeline suite: the ROS 2 nodes as deployed (child processes), measured from outside.

Processes: ``sim`` (sim_bridge.sim_node), ``controller``
(dlc_ros.nodes.controller_node, tracking variant, pre-trained weights),
``trajectory`` (the paper's lemniscate from home) and, for the "with
recording" case, ``recorder`` (all topics to an MCAP in a temp dir).  A
probe node in this process subscribes ``/joint_states`` and
``/forward_velocity_controller/commands`` and timestamps every arrival
(time.perf_counter).

- lockstep real-time factor: simulated time (joint-state stamps) over wall
  time in a window after warm-up, with and without the recorder;
- realtime mode at 500 Hz: joint-state-to-command latency, the arrival of
  each command minus the arrival of the newest joint state before it (both
  seen by the probe, so transport to the probe cancels to first order),
  median and p99, plus the fraction of states left without a command.

Figures only; the ROS domain is the caller's ROS_DOMAIN_ID or a free one.
"""

import os
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np

from dlc_ros import contract
from dlc_ros.bench.metrics import timing_figures
from dlc_ros.bench.pretrained import pretrained_weights
from dlc_ros.core.config import ControllerConfig
from dlc_ros.ros.domain import ros_domain
from dlc_ros.trajectory import shapes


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


def _start(module, *args, ros=()):
    cmd = [sys.executable, '-m', module, *args]
    if ros:
        cmd += ['--ros-args', *[a for kv in ros for a in ('-p', kv)]]
    return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


class _Probe:
    """Arrival times of joint states (with stamps) and commands."""

    def __init__(self, ctx):
        import rclpy
        from dlc_ros.ros import topics
        self.node = rclpy.create_node('dlc_benchmark_probe', context=ctx)
        self.states, self.commands = [], []
        sensor = topics.profile('sensor')
        topics.subscription(self.node, contract.JOINT_STATES, self._on_state, sensor)
        topics.subscription(self.node, contract.COMMANDS, self._on_command, sensor)

    def _on_state(self, msg):
        st = msg.header.stamp
        self.states.append((time.perf_counter(), st.sec + st.nanosec * 1e-9))

    def _on_command(self, msg):
        self.commands.append(time.perf_counter())


def _session(mode, record, seconds, warmup, weights, rate, startup_timeout=60.0):
    """Run one pipeline session; return the probe's (states, commands) in the window."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    home = [float(v) for v in shapes.PAPER_HOME_POSITION]
    procs = []
    tmp = tempfile.mkdtemp(prefix='dlc_bench_')
    with ros_domain() as did:
        ctx = Context()
        rclpy.init(context=ctx, domain_id=did)
        stop = threading.Event()
        spin = None
        try:
            probe = _Probe(ctx)
            executor = SingleThreadedExecutor(context=ctx)
            executor.add_node(probe.node)
            spin = threading.Thread(target=_spin, args=(executor, stop), daemon=True)
            spin.start()
            if record:
                procs.append(_start('dlc_ros.recording.recorder_node', '--output',
                                    os.path.join(tmp, 'run.mcap')))
            procs.append(_start('dlc_ros.nodes.controller_node', ros=(
                f'weights_file:={weights}', 'variant:=tracking', 'kp_initial:=10.0',
                'kp_final:=10.0')))
            procs.append(_start('sim_bridge.sim_node', ros=(
                f'mode:={mode}', f'publish_rate:={float(rate)}')))
            procs.append(_start('dlc_ros.nodes.trajectory_node', ros=(
                'kind:=lemniscate', 'laps:=10', 'use_start_position:=true',
                f'start_position:={home}', 'start_duration:=8.0')))
            deadline = time.monotonic() + startup_timeout
            while len(probe.commands) < 10:
                if time.monotonic() > deadline:
                    raise RuntimeError('the pipeline did not start (no commands)')
                if any(p.poll() is not None for p in procs):
                    raise RuntimeError('a pipeline process exited during start-up')
                time.sleep(0.05)
            t0 = time.perf_counter() + warmup
            time.sleep(warmup + seconds)
            t1 = time.perf_counter()
        finally:
            stop.set()
            if spin is not None:
                spin.join(timeout=5.0)
            for p in reversed(procs):
                p.terminate()
            for p in procs:
                try:
                    p.wait(timeout=10.0)
                except subprocess.TimeoutExpired:
                    p.kill()
            rclpy.try_shutdown(context=ctx)
    states = [s for s in probe.states if t0 <= s[0] <= t1]
    commands = [c for c in probe.commands if t0 <= c <= t1]
    return states, commands


def _spin(executor, stop):
    while not stop.is_set():
        executor.spin_once(timeout_sec=0.05)


def _rtf(states):
    if len(states) < 2:
        return None
    return (states[-1][1] - states[0][1]) / (states[-1][0] - states[0][0])


def _latency(states, commands):
    arrivals = np.array([s[0] for s in states])
    lat = []
    for c in commands:
        i = np.searchsorted(arrivals, c) - 1
        if i >= 0:
            lat.append(c - arrivals[i])
    return lat


def run(seconds=10.0, warmup=3.0, rate=500.0, log=print):
    """Return the pipeline figures (dict); raises RuntimeError if it cannot start."""
    weights = pretrained_weights(ControllerConfig.tracking(), log=log)
    out = {}
    for record in (False, True):
        states, _ = _session('lockstep', record, seconds, warmup, weights, rate)
        key = 'lockstep_rtf_recording' if record else 'lockstep_rtf'
        out[key] = _rtf(states)
        log(f'  lockstep {"with" if record else "without"} recording: real-time factor '
            f'{out[key]:.2f}' if out[key] else '  lockstep: no states')
    states, commands = _session('realtime', False, seconds, warmup, weights, rate)
    lat = _latency(states, commands)
    out['realtime_rate_hz'] = (len(states) - 1) / (states[-1][0] - states[0][0]) \
        if len(states) > 1 else None
    out['latency'] = timing_figures(lat) if lat else None
    out['states_without_command'] = max(0, len(states) - len(commands)) / max(1, len(states))
    if out['latency']:
        log(f'  realtime {rate:g} Hz: joint state -> command latency median '
            f'{out["latency"]["median_us"]:.0f} us, p99 {out["latency"]["p99_us"]:.0f} us')
    return out
