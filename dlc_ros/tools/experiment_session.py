"""
One experiment run over ROS 2: sim, controller and recorder as child processes.

The experiment's own node (``dlc_experiment``) publishes the desired
trajectory once the controller and the recorder subscribed it (the
controller's subscription is volatile, docs/interface.md) with an explicit
``header.stamp`` = the start time S0 in simulated time, so the lap timing written into the
recording's ``dlc_ros`` metadata (lap_start = S0 + Plan.shape_start) is exact
before anything moves, and follows progress from the ``/diagnostics`` of the
simulator (sim_time) and the controller (status).

Start-up order, so that nothing that matters goes unrecorded: the
experiment's node first offers every contract topic itself (placeholder
publishers of the right type and the nodes' QoS, never publishing), the
recorder is started and subscribes them all from the graph; only then come
the controller (wait until it and the recorder subscribe the trajectory) and
the simulator, so sim time cannot advance before every topic is recorded
(whatever the mode and however slow the recorder's discovery is under load).
The placeholders go once the real publishers are there.  Stop: controller
(zero command), simulator, recorder (finishes the MCAP).
"""

import fnmatch
import os
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rcl_interfaces.msg import Log
from rcl_interfaces.srv import SetParameters
from rosgraph_msgs.msg import Clock
from trajectory_msgs.msg import MultiDOFJointTrajectory

from dlc_ros import contract
from dlc_ros.contract import DIAGNOSTICS, Level, TRAJECTORY
from dlc_ros.ros import conversions
from dlc_ros.ros.diagnostics import find_value
from dlc_ros.ros.qos import COMMAND_QOS, TRAJECTORY_PUB_QOS
from dlc_ros.ros.topics import message_type
from dlc_ros.tools.children import ChildError, Children, wait_until

#: QoS of the placeholders: the one of every simulator and controller publisher (reliable,
#: volatile, depth 10), so the recorder's request adapted to it matches the real publishers.
PLACEHOLDER_QOS = COMMAND_QOS
#: /rosout as rclpy publishes it (reliable, transient local): a line logged before the
#: match is still delivered.
ROSOUT_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: s the recorder gets to stop when it merges tap spools (a 3-lap run: ~0.5 million messages)
MERGE_TIMEOUT = 300.0


class Monitor:
    """The experiment's node: trajectory publisher and diagnostics listener."""

    def __init__(self, context):
        self.node = rclpy.create_node('dlc_experiment', context=context)
        self.pub = self.node.create_publisher(MultiDOFJointTrajectory, TRAJECTORY,
                                              TRAJECTORY_PUB_QOS)
        self.sim_time = 0.0
        self.rtf = None
        self.controller = {}
        self.controller_errors = []
        self.placeholders = {}
        self.node.create_subscription(DiagnosticArray, DIAGNOSTICS, self._on_diag, 10)
        self.events, self.applied = [], []
        # the controller's INFO 'trajectory accepted' on /rosout: its diagnostics run on sim
        # time, which does not advance before the simulator starts
        self.plan_accepted = False
        self.node.create_subscription(Log, '/rosout', self._on_log, ROSOUT_QOS)

    def _on_log(self, msg):
        if msg.name == 'dlc_controller' and msg.msg.startswith('trajectory accepted'):
            self.plan_accepted = True

    def schedule(self, events):
        """Set parameters on /sim when /clock reaches each (time s, {name: value}) of events."""
        self.events = sorted(events, key=lambda e: e[0])
        if self.events:
            self._params = self.node.create_client(SetParameters, '/sim/set_parameters')
            self.node.create_subscription(Clock, contract.CLOCK.name, self._on_clock, 10)

    def _on_clock(self, msg):
        t = msg.clock.sec + msg.clock.nanosec * 1e-9
        while self.events and t >= self.events[0][0]:
            planned, params = self.events.pop(0)
            request = SetParameters.Request(parameters=[
                Parameter(k, value=v).to_parameter_msg() for k, v in params.items()])
            record = dict(planned=planned, clock=t, params=params, successful=None)
            self.applied.append(record)
            self._params.call_async(request).add_done_callback(
                lambda fut, r=record: r.update(
                    successful=all(x.successful for x in fut.result().results)))

    def _on_diag(self, msg):
        for st in msg.status:
            values = {kv.key: kv.value for kv in st.values}
            if st.name.startswith('sim'):
                self.sim_time = float(find_value(values, 'sim_time', self.sim_time))
                self.rtf = values.get('real_time_factor', self.rtf)
            elif st.name.startswith('dlc_controller'):
                self.controller = values
                if values.get('status') == Level.ERROR:
                    self.controller_errors.append(values.get('reason', ''))

    def announce(self, topics):
        """Offer ``topics`` (contract names) by placeholder publishers that never publish."""
        self.placeholders = {t: self.node.create_publisher(message_type(contract.topic(t)), t,
                                                           PLACEHOLDER_QOS)
                             for t in topics}

    def has_real_publisher(self, topic):
        """Tell whether a node other than this one publishes ``topic``."""
        me = self.node.get_name()
        return any(info.node_name != me
                   for info in self.node.get_publishers_info_by_topic(topic))

    def retire_placeholders(self):
        """Destroy the placeholder publishers (the real ones took over)."""
        for pub in self.placeholders.values():
            self.node.destroy_publisher(pub)
        self.placeholders = {}

    def subscribed_by(self, topic, node_name):
        """Tell whether node ``node_name`` subscribes ``topic``."""
        return any(info.node_name == node_name
                   for info in self.node.get_subscriptions_info_by_topic(topic))

    def publish_plan(self, plan, start):
        """Publish ``plan`` (compose.Plan) to start at simulated time ``start`` (s)."""
        self.pub.publish(conversions.trajectory_msg(
            plan.times, plan.positions, plan.velocities, stamp=conversions.sec_to_time(start)))


def run_session(spec, log=print):
    """
    Run one variant; return a dict (wall time, sim time, recorder readiness, exit codes).

    ``spec`` keys: name, run_dir, log_dir, mcap, plan, start (S0), end (sim s to run to),
    controller_ros_args, sim_ros_args, recorder_args, topics, timeout (wall s without
    progress), startup_timeout; optional: tapped (fnmatch patterns of the topics the
    nodes record in-process, dlc_ros.recording.tap: the recorder does not subscribe
    them) and tap_files (their spools, removed once the recorder merged them and
    exited 0).
    """
    ctx = Context()
    # the experiment's own signal handling (KeyboardInterrupt) stops the children
    rclpy.init(context=ctx, signal_handler_options=SignalHandlerOptions.NO)
    children = Children(spec['log_dir'])
    executor = SingleThreadedExecutor(context=ctx)
    stop = threading.Event()
    monitor = Monitor(ctx)
    executor.add_node(monitor.node)
    spinner = threading.Thread(target=_spin, args=(executor, stop), daemon=True)
    spinner.start()
    out = {'variant': spec['name']}
    t_wall = time.monotonic()
    monitor.schedule(spec.get('sim_events', ()))
    try:
        topics = [t for t in spec['topics'] if t != TRAJECTORY]
        monitor.announce(topics)
        up = spec['startup_timeout']
        # no use_sim_time: the recorder's discovery timer must run before /clock exists
        children.start('recorder', 'dlc_ros.recording.recorder_node', spec['recorder_args'])
        tapped = spec.get('tapped', ())
        for topic in spec['topics']:
            if any(fnmatch.fnmatchcase(topic, pattern) for pattern in tapped):
                continue  # recorded by its node (record_tap), never subscribed
            wait_until(lambda t=topic: monitor.subscribed_by(t, 'recorder'), up,
                       f'the recorder to subscribe {topic}', children)
        children.start('controller', 'dlc_ros.nodes.controller_node', (),
                       spec['controller_ros_args'])
        wait_until(lambda: monitor.pub.get_subscription_count() >= 2, up,
                   'the controller and the recorder to subscribe the trajectory', children)
        # after the match: the controller's subscription is volatile (docs/interface.md)
        monitor.publish_plan(spec['plan'], spec['start'])
        if spec.get('wait_for_plan'):
            # fault: a 90-lap plan (181,501 points) took the controller seconds to convert;
            # the realtime simulator ran on and the plan's start was refused as past
            wait_until(lambda: monitor.plan_accepted, up,
                       'the controller to accept the trajectory', children)
        children.start('sim', 'sim_bridge.sim_node', (), spec['sim_ros_args'],
                       spec.get('sim_prefix', ()))
        wait_until(lambda: all(monitor.has_real_publisher(t) for t in topics), up,
                   'the simulator and the controller to publish every topic', children)
        monitor.retire_placeholders()
        # the last /diagnostics stamp, a lower bound (the summary has the first recorded stamps)
        if monitor.sim_time >= spec['start']:
            log(f'{spec["name"]}: warning: the nodes were up only after sim time '
                f'{monitor.sim_time:.2f} s (trajectory starts at {spec["start"]:.2f} s)')
        out['startup_wall'] = time.monotonic() - t_wall
        _follow(monitor, children, spec, log)
        out['sim_time'] = monitor.sim_time
    finally:
        # the recorder copies the tap spools into the MCAP at its stop: give it the time
        out['exit_codes'] = children.stop(
            ['controller', 'sim', 'recorder'],
            timeouts={'recorder': MERGE_TIMEOUT} if spec.get('tap_files') else None)
        out['wall'] = time.monotonic() - t_wall
        out['controller_errors'] = sorted(set(monitor.controller_errors))
        out['sim_events'] = monitor.applied
        stop.set()
        spinner.join(timeout=5.0)
        executor.shutdown(timeout_sec=1.0)
        monitor.node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    if out['exit_codes'].get('recorder') not in (0, None):
        raise ChildError(f'recorder exited with code {out["exit_codes"]["recorder"]} '
                         f'(log {children.items["recorder"].log_path})')
    for path in spec.get('tap_files', ()):  # merged into the MCAP: the copy is redundant
        try:
            os.remove(path)
        except OSError:
            pass
    return out


def _follow(monitor, children, spec, log):
    """Wait until sim time reaches spec['end'], printing progress; raise on a stall."""
    end = spec['end']
    last_t, last_change = -1.0, time.monotonic()
    next_print = time.monotonic()
    while monitor.sim_time < end:
        children.check()
        now = time.monotonic()
        if monitor.sim_time != last_t:
            last_t, last_change = monitor.sim_time, now
        elif now - last_change > spec['timeout']:
            raise ChildError(f'{spec["name"]}: simulated time stuck at {last_t:.2f} s for '
                             f'{spec["timeout"]:g} s (logs in {spec["log_dir"]})')
        if now >= next_print:
            c = monitor.controller
            err = find_value(c, 'tracking_error_norm')
            err = f', |dx| {float(err) * 1e3:.2f} mm' if err else ''
            log(f'{spec["name"]}: sim {monitor.sim_time:6.1f} / {end:.1f} s '
                f'(real-time factor {monitor.rtf or "?"}; controller {c.get("status", "?")}'
                f'{err})')
            next_print = now + 5.0
        time.sleep(0.05)


def _spin(executor, stop):
    while not stop.is_set():
        executor.spin_once(timeout_sec=0.05)
