"""
Partitions and a bad link between two hosts, run inside the controller's namespace.

Started by ``test_faults_network.py`` as
``ip netns exec <name>_ctl python test/netns_scenario.py --name N --weights W --out DIR``
(the environment of :meth:`TwoHosts.env`).  In this process: the controller
(in-process, as in the fault suite's :class:`Loop`) and a probe that sends
the trajectory and keeps every command, joint state and tracking error with
its arrival time.  In the simulator's namespace, as child processes: the
realtime simulator (command timeout on) and a recorder of what the simulator
side sees (DIR/sim_side.mcap).

The controller learns as in the experiment (``--frozen``: weights frozen):
the learning settings of ``experiment --variant tracking`` (config/tracking.yaml
with config/experiment_tracking.yaml, read by dlc_ros.experiment_config),
pre-trained near home, where the circle is.  Cases, one after the other while
a slow circle is tracked: the link down
for 0.2 s, 2 s and 10 s; down, MTU 576, up again; 20 flaps in 5 s.  After
each, when the controller's watchdog fired, the probe sends the trajectory
again (a trajectory never resumes by itself after a watchdog recovery), as an
operator would.  Per case DIR/scenario.json gets the wall times, what the
controller commanded during the outage, when states came back and when
tracking was within the bound again, the largest |dx| until then and the
relative error of the learned Jacobian before the fault and at that time;
after the last case the circle is tracked for ``HOLD`` s more (the largest
|dx| then: no drift after the faults).
"""

import argparse
import json
import os
import sys
import time

from faults_support import Loop, PERIOD, stamp_sec
from harness import NodeProcess, RosHarness, wait_for
import numpy as np

from dlc_ros import experiment_config
from dlc_ros.core.config import PARAMETER_SPECS
from dlc_ros.core.network import STRUCTURAL_SETTINGS
from dlc_ros.robots.ur5e import HOME_Q, position_jacobian, tool0_position
from dlc_ros.tools.two_hosts import CTL, SIM, TwoHosts

RADIUS, PERIOD_CIRCLE, DURATION = 0.02, 8.0, 400.0  # m, s, s: a slow circle
BOUND = 0.003  # m, |dx| counted as tracking again
STEADY = 0.5  # s within BOUND to count as tracking
LAG = 1.0  # s, executor lag allowed on the loaded machine (callbacks ran up to ~0.7 s late)
HOLD = 20.0  # s of tracking after the last case
CASES = (('cut_0.2s', 'cut', 0.2), ('cut_2s', 'cut', 2.0), ('cut_10s', 'cut', 10.0),
         ('mtu_576', 'mtu', 576), ('flap_20x', 'flap', 20))


def circle(t0=1.0):
    """Return (times, positions, velocities) of the circle, first point at ``t0`` s."""
    times = np.arange(t0, DURATION, 0.05)
    w = 2 * np.pi / PERIOD_CIRCLE
    ph = w * (times - t0)
    x0 = tool0_position(HOME_Q)
    pos = x0 + RADIUS * np.stack([np.sin(ph), np.zeros_like(ph), 1.0 - np.cos(ph)], axis=1)
    vel = RADIUS * w * np.stack([np.cos(ph), np.zeros_like(ph), np.sin(ph)], axis=1)
    return times, pos, vel


class NetLoop(Loop):
    """The fault suite's loop with the simulator on the other host."""

    def __init__(self, ros, hosts, **kwargs):
        self.hosts = hosts
        self.published = []  # (monotonic, 'step' or the zero's reason) at publication
        self.resends = 0  # trajectories sent again after a watchdog recovery dropped one
        super().__init__(ros, sim_process=True, **kwargs)
        ctrl, zero_out, step = self.ctrl, self.ctrl._zero_out, self.ctrl.io.publish_step

        def on_zero(status, reason=None):
            self.published.append((time.monotonic(), f'{status} {reason}'))
            return zero_out(status, reason)

        def on_step(*args, **kwargs):
            self.published.append((time.monotonic(), 'step'))
            return step(*args, **kwargs)

        ctrl._zero_out, ctrl.io.publish_step = on_zero, on_step

    def start_sim(self, process=False):
        """Start the simulator in the simulator's namespace."""
        from faults_support import ros_args
        self.sim_proc = NodeProcess('sim_bridge.sim_node', ros_args=ros_args(self.sim_values),
                                    log_path=f'{self.log_dir}/sim.log', env=self.hosts.env(SIM),
                                    prefix=self.hosts.prefix(SIM))
        return self.sim_proc


def arrivals(collector):
    """Return [(monotonic arrival, msg)] of a Collector."""
    with collector._lock:
        return list(collector.messages)


def steady_after(errors, t_from, bound=BOUND, steady=STEADY):
    """Return the first arrival >= t_from after which |dx| < bound for ``steady`` s, or None."""
    start = None
    for t, msg in arrivals(errors):
        if t < t_from:
            continue
        v = msg.vector
        if np.linalg.norm([v.x, v.y, v.z]) < bound:
            start = t if start is None else start
            if t - start >= steady:
                return start
        else:
            start = None
    return None


def wait_tracking(loop, t_from, what, timeout=60.0):
    """
    Wait until |dx| < BOUND for STEADY s after ``t_from``; return when that began.

    Any watchdog recovery drops the trajectory (also one from a scheduling
    stall of the loaded machine, outside the cases): it is sent again then,
    as an operator would.
    """
    deadline = time.monotonic() + timeout
    sent = None  # accepted count when the last re-send went out: one re-send at a time
    while time.monotonic() < deadline:
        t = steady_after(loop.errors, t_from)
        if t is not None:
            return t
        accepted = loop.ctrl.board.counter('accepted_trajectories')
        if not loop.ctrl.tracker.active and (sent is None or accepted > sent):
            sent = accepted
            loop.send_trajectory(*circle())
            loop.resends += 1
        time.sleep(0.2)
    raise AssertionError(f'timed out after {timeout:g} s waiting for {what}')


def learning_settings(frozen=False):
    """Return the experiment's tracking learning settings (learning off if ``frozen``)."""
    merged = experiment_config.params('tracking')
    # every core setting but the network's structure (that comes with the weights file)
    core = {spec.name for spec in PARAMETER_SPECS} - set(STRUCTURAL_SETTINGS)
    out = {k: v for k, v in merged.items() if k in core}
    # the experiment's gains per step (eta_mode per_step, learning_gain_limit per step) at
    # this loop's 100 Hz: its period, not the experiment's 2 ms
    out['control_period'] = PERIOD
    if frozen:
        out['learning_enabled'] = False
    return out


def jacobian_error(loop):
    """Return ||J_hat - J|| / ||J|| of the controller's last step at the last joint state."""
    res, js = loop.ctrl.last_result, loop.states.last()
    if res is None or js is None:
        return None
    true = position_jacobian(np.asarray(js.position, dtype=float))[:, :3]
    return float(np.linalg.norm(res.jacobian - true) / np.linalg.norm(true))


def max_error_mm(errors, t0, t1):
    """Return the largest |dx| (mm) arrived in [t0, t1] (None if none)."""
    vals = [np.linalg.norm([m.vector.x, m.vector.y, m.vector.z]) for t, m in arrivals(errors)
            if t0 <= t <= t1]
    return round(1e3 * float(max(vals)), 3) if vals else None


def run_case(loop, hosts, name, kind, value, log):
    """Inject one fault; return its figures."""
    ctrl = loop.ctrl
    t_ready = time.monotonic()
    wait_tracking(loop, t_ready, f'{name}: tracking within {BOUND * 1e3:g} mm before the fault')
    jac_before = jacobian_error(loop)
    wd0 = ctrl.board.counter('watchdog_zeros')
    wall_down, t_down = time.time(), time.monotonic()
    if kind == 'cut':
        hosts.set_link(False)
        wall_cut = time.time()  # ip itself can take a second or more on the loaded machine
        time.sleep(value)
        hosts.set_link(True)
    elif kind == 'mtu':
        hosts.set_link(False)
        wall_cut = time.time()
        hosts.set_mtu(value)
        time.sleep(0.2)
        hosts.set_link(True)
    else:  # down at t0 + k 0.25 s, up 0.125 s later (ip itself takes time under load)
        wall_cut = wall_down
        for k in range(int(value)):
            for up, at in ((False, 0.25 * k), (True, 0.25 * k + 0.125)):
                time.sleep(max(0.0, t_down + at - time.monotonic()))
                hosts.set_link(up)
    wall_up, t_up = time.time(), time.monotonic()
    out = dict(name=name, kind=kind, value=value, wall_down=wall_down, wall_cut=wall_cut,
               wall_up=wall_up,
               t_down=t_down, t_up=t_up, outage_s=t_up - t_down)
    wait_for(lambda: any(t > t_up for t, _ in arrivals(loop.states)), 60.0,
             f'{name}: joint states back')
    out['states_back_s'] = min(t for t, _ in arrivals(loop.states) if t > t_up) - t_up
    out['watchdog_fired'] = ctrl.board.counter('watchdog_zeros') > wd0
    # what the controller published during the outage, timed at publication
    events = [(t, what) for t, what in loop.published if t_down < t <= t_up]
    wd = [t for t, what in events if 'watchdog' in what]
    out['commands_during_outage'] = len(events)
    out['watchdog_zero_published'] = bool(wd)
    # steps of states that arrived before the cut but ran late on the loaded executor can
    # follow the first watchdog zero; none may come later than LAG after the timeout
    late = t_down + ctrl.p['joint_state_timeout'] + LAG
    out['steps_after_timeout_and_lag'] = sum(1 for t, what in events
                                             if t > late and what == 'step')
    # the last word was a zero: the watchdog's, or the first state's after the link came
    # back (it can arrive before t_up is read, the sim answering within ms)
    out['last_published'] = events[-1][1] if events else None
    out['last_published_is_zero'] = bool(events) and events[-1][1] != 'step'
    resends = loop.resends
    out['tracking_again_s'] = wait_tracking(
        loop, t_up, f'{name}: tracking within {BOUND * 1e3:g} mm again') - t_up
    out['resent'] = loop.resends > resends  # the watchdog recovery dropped the trajectory
    out['max_error_after_mm'] = max_error_mm(loop.errors, t_up,
                                             t_up + out['tracking_again_s'] + STEADY)
    out['jacobian_error_before'] = jac_before
    out['jacobian_error_after'] = jacobian_error(loop)
    if kind == 'mtu':
        accepted = ctrl.board.counter('accepted_trajectories')
        loop.send_trajectory(*circle())  # a large message over the small MTU
        wait_for(lambda: ctrl.board.counter('accepted_trajectories') > accepted, 30.0,
                 'the trajectory over MTU 576')
        wait_tracking(loop, time.monotonic(), 'tracking over MTU 576')
        out['trajectory_over_small_mtu_accepted'] = True
        hosts.set_mtu(1500)
    log(f'{name}: {json.dumps(out)}')
    return out


def main(argv=None):
    """Run every case; write DIR/scenario.json; return 0 (1 when a case failed)."""
    p = argparse.ArgumentParser()
    p.add_argument('--name', required=True)
    p.add_argument('--weights', required=True)
    p.add_argument('--out', required=True)
    p.add_argument('--cases', nargs='*', default=[c[0] for c in CASES])
    p.add_argument('--frozen', action='store_true', help='learning off (weights frozen)')
    p.add_argument('--hold', type=float, default=HOLD,
                   help=f's of tracking after the last case (default {HOLD:g})')
    args = p.parse_args(argv)
    hosts = TwoHosts(args.name)

    def log(text):
        print(f'[scenario] {text}', flush=True)

    domain = int(os.environ['ROS_DOMAIN_ID'])
    ros = RosHarness(domain)
    rec = loop = None
    result = {'cases': [], 'error': None}
    marks = []  # (monotonic, what): case starts, for reading tracking_error_mm
    try:
        rec = NodeProcess('dlc_ros.recording.recorder_node', env=hosts.env(SIM),
                          prefix=hosts.prefix(SIM),
                          log_path=os.path.join(args.out, 'sim_side_recorder.log'),
                          args=['--output', os.path.join(args.out, 'sim_side.mcap'),
                                '--flush-period', '0.2', '--topics', '/diagnostics',
                                '/joint_states', '/forward_velocity_controller/commands'])
        loop = NetLoop(ros, hosts, log_dir=args.out, sim=dict(
            mode='realtime', command_timeout_enabled=True, command_timeout=0.1,
            diagnostics_period=0.1), controller=dict(
            weights_file=args.weights, joint_state_timeout=0.5, pose_timeout=0.5,
            **learning_settings(args.frozen)))
        wait_for(lambda: len(loop.states) > 50, 60.0, 'joint states from the other host')
        loop.send_trajectory(*circle())
        loop.tracking(timeout=60.0)
        before = hosts.counters(CTL)
        for name, kind, value in CASES:
            if name in args.cases:
                marks.append([time.monotonic(), name])
                result['cases'].append(run_case(loop, hosts, name, kind, value, log))
        # tracking goes on after the faults: the largest |dx| over HOLD s (no drift)
        wait_tracking(loop, time.monotonic(), 'tracking after the last case')
        t_hold = time.monotonic()
        marks.append([t_hold, 'hold'])
        while time.monotonic() - t_hold < args.hold:  # the Jacobian's error over time
            time.sleep(min(5.0, args.hold))
            result.setdefault('hold_jacobian_error', []).append(
                [round(time.monotonic() - t_hold, 2), jacobian_error(loop)])
        result['hold'] = dict(seconds=time.monotonic() - t_hold,
                              max_error_mm=max_error_mm(loop.errors, t_hold, time.monotonic()),
                              jacobian_error=jacobian_error(loop), resends=loop.resends)
        result['learning'] = learning_settings(args.frozen)
        after = hosts.counters(CTL)
        result['link_rx_bytes'] = after['rx_bytes'] - before['rx_bytes']
        loop.assert_commands_safe()
        result['commands_safe'] = True
        result['sim_alive'] = loop.sim_proc.alive()
        result['last_state_stamp'] = stamp_sec(loop.states.last())
    except Exception as exc:  # noqa: BLE001 - reported in the JSON and the exit code
        result['error'] = f'{type(exc).__name__}: {exc}'
        log(result['error'])
    finally:
        if loop is not None:
            rows = arrivals(loop.errors)[::10]  # |dx| over time, for the record
            result['tracking_error_mm'] = [
                [round(t, 3), round(1e3 * float(np.linalg.norm(
                    [m.vector.x, m.vector.y, m.vector.z])), 3)] for t, m in rows]
            result['marks'] = marks
            loop.stop()
        if rec is not None:
            result['sim_recorder_exit'] = rec.stop()
        ros.close()
        with open(os.path.join(args.out, 'scenario.json'), 'w', encoding='utf-8') as f:
            json.dump(result, f, indent=1)
    return 1 if result['error'] else 0


if __name__ == '__main__':
    sys.exit(main())
