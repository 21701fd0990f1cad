"""
The rclpy floor: a two-process JointState ping-pong, for the pipeline figures.

An echo process (:func:`echo_main`) answers every ``/dlc_bench/ping``
JointState on ``/dlc_bench/pong``; this process sends one ping per period
(500 Hz), waits for its pong and times the round trip with
time.perf_counter.  Same message type, QoS (sensor data) and executor
choice as the pipeline, nothing of the package in between: what rclpy and
the DDS layer cost on this machine, to read the pipeline's latency against.
The CPU time per round trip of each side (every thread of the process:
executor, DDS threads) is the reference for the nodes' CPU per step: one
side takes a message and writes one to a reader in the other process, as
the simulator and the controller do once per lockstep step.
"""

import argparse
import os
import subprocess
import sys
import threading
import time

from dlc_ros.bench.metrics import timing_figures
from dlc_ros.bench.procfs import cpu_seconds
from dlc_ros.ros.domain import ros_domain
from dlc_ros.ros.executors import EXECUTORS, make_executor

PING, PONG = '/dlc_bench/ping', '/dlc_bench/pong'


def echo_main(argv=None):
    """Entry point of the echo process: answer each ping with the same message."""
    import rclpy
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState
    parser = argparse.ArgumentParser(prog='pingpong-echo')
    parser.add_argument('--executor', choices=EXECUTORS, default='single')
    args = parser.parse_args(argv)
    rclpy.init()
    node = rclpy.create_node('dlc_bench_echo')
    pub = node.create_publisher(JointState, PONG, qos_profile_sensor_data)
    node.create_subscription(JointState, PING, lambda msg: pub.publish(msg),
                             qos_profile_sensor_data)
    executor = make_executor(args.executor)
    executor.add_node(node)
    _spin(executor, rclpy.get_default_context())
    rclpy.try_shutdown()
    return 0


def run(executor='single', pings=2000, rate=500.0, timeout=30.0):
    """
    Return timing_figures of the round trips (plus 'lost', 'executor', 'cpu_us_per_rtt').

    ``cpu_us_per_rtt``: {'ping': this process, 'echo': the echo process},
    CPU us per round trip over the timed pings (Linux; {} elsewhere).
    """
    import rclpy
    from rclpy.context import Context
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState
    with ros_domain() as did:
        echo = subprocess.Popen([sys.executable, '-m', 'dlc_ros.bench.pingpong', '--executor',
                                 executor], stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL, env=dict(os.environ))
        ctx = Context()
        rclpy.init(context=ctx, domain_id=did)
        try:
            node = rclpy.create_node('dlc_bench_ping', context=ctx)
            got = threading.Event()
            pub = node.create_publisher(JointState, PING, qos_profile_sensor_data)
            node.create_subscription(JointState, PONG, lambda msg: got.set(),
                                     qos_profile_sensor_data)
            ex = make_executor(executor, context=ctx)
            ex.add_node(node)
            spin = threading.Thread(target=_spin, args=(ex, ctx), daemon=True)
            spin.start()
            msg = JointState(name=[f'j{i}' for i in range(6)], position=[0.1] * 6,
                             velocity=[0.0] * 6, effort=[0.0] * 6)
            deadline = time.monotonic() + timeout
            while True:            # discovery: until a ping is answered
                got.clear()
                pub.publish(msg)
                if got.wait(0.1):
                    break
                if time.monotonic() > deadline or echo.poll() is not None:
                    raise RuntimeError('ping-pong echo did not answer')
            rtt, lost, period = [], 0, 1.0 / rate
            cpu0 = time.process_time(), cpu_seconds(echo.pid)
            next_t = time.perf_counter()
            for _ in range(pings):
                got.clear()
                t0 = time.perf_counter()
                pub.publish(msg)
                if got.wait(0.1):
                    rtt.append(time.perf_counter() - t0)
                else:
                    lost += 1
                next_t += period
                time.sleep(max(0.0, next_t - time.perf_counter()))
            cpu1 = time.process_time(), cpu_seconds(echo.pid)
        finally:
            echo.terminate()
            try:
                echo.wait(timeout=10.0)
            except subprocess.TimeoutExpired:
                echo.kill()
            rclpy.try_shutdown(context=ctx)
    out = timing_figures(rtt) if rtt else {'n': 0}
    out.update(lost=lost, executor=executor, loadavg=list(os.getloadavg()))
    out['cpu_us_per_rtt'] = {}
    if pings and None not in (cpu0[1], cpu1[1]):
        out['cpu_us_per_rtt'] = {'ping': (cpu1[0] - cpu0[0]) / pings * 1e6,
                                 'echo': (cpu1[1] - cpu0[1]) / pings * 1e6}
    return out


def _spin(executor, ctx):
    while ctx.ok():
        try:
            executor.spin_once(timeout_sec=0.05)
        except BaseException:  # noqa: B902 - the context went away
            return


if __name__ == '__main__':
    sys.exit(echo_main())
