"""
Simulator benchmark: real-time factors and servo lag (not a test).

* ``core``: the bare MuJoCo core (:class:`sim_bridge.sim_core.ArmSim`)
  stepping with a constant command; real-time factor = simulated / wall time.
* ``node``: the ``sim`` node in lockstep mode (child process, as deployed)
  answered by a trivial responder (this process) that sends one constant
  command per received ``/joint_states``; real-time factor from the stamps.
* ``lag``: velocity step response of each joint at home (time to 63 % and
  95 % of a small and of a full pi rad/s step), the numbers quoted in
  :mod:`sim_bridge.sim_core`.

``run(...) -> dict`` is what the ``benchmark`` executable calls; ``main()``
prints the numbers (``python -m sim_bridge.bench``).
"""

import argparse
import os
import sys
import threading
import time

import numpy as np

from dlc_ros import contract, robots
from dlc_ros.ros.domain import ros_domain
from sim_bridge.sim_core import ArmSim


def core_rtf(seconds=10.0, control_period=0.002):
    """Return the bare core's real-time factor and wall time per step (s)."""
    sim = ArmSim(control_period=control_period)
    sim.set_velocity_command(np.full(sim.num_joints, 0.3))
    t0 = time.perf_counter()
    n = sim.step_for(seconds)
    wall = time.perf_counter() - t0
    return {'core_rtf': seconds / wall, 'core_step_us': wall / n * 1e6}


def servo_lag(amplitudes=(0.2, np.pi), periods=100):
    """Return {joint: {amplitude: (t63, t95) s}} of single-joint velocity steps."""
    out = {}
    for j, name in enumerate(ArmSim().joint_names):
        out[name] = {}
        for amp in amplitudes:
            sim = ArmSim()
            cmd = np.zeros(sim.num_joints)
            cmd[j] = amp
            sim.set_velocity_command(cmd)
            v = np.empty(periods)
            for k in range(periods):
                sim.step()
                v[k] = sim.qdot[j]
            t63 = (np.argmax(v >= 0.632 * amp) + 1) * sim.control_period
            t95 = (np.argmax(np.abs(v - amp) <= 0.05 * amp) + 1) * sim.control_period
            out[name][float(amp)] = (float(t63), float(t95))
    return out


def node_rtf(seconds=5.0, publish_rate=500.0, warmup=1.0, startup_timeout=30.0):
    """Return the lockstep node's real-time factor with a trivial responder."""
    import subprocess

    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    with ros_domain() as did:
        proc = subprocess.Popen(
            [sys.executable, '-m', 'sim_bridge.sim_node',
             '--ros-args', '-p', 'mode:=lockstep', '-p', f'publish_rate:={float(publish_rate)}'],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        ctx = Context()
        rclpy.init(context=ctx, domain_id=did)
        try:
            node = rclpy.create_node('sim_bench_responder', context=ctx)
            pub = node.create_publisher(Float64MultiArray, contract.COMMANDS, 10)
            joints = robots.get().num_joints
            cmd = Float64MultiArray(data=[0.05, -0.05, 0.05] + [0.0] * (joints - 3))
            samples = []

            def on_state(msg):
                pub.publish(cmd)
                st = msg.header.stamp
                samples.append((time.perf_counter(), st.sec + st.nanosec * 1e-9))

            node.create_subscription(JointState, contract.JOINT_STATES, on_state,
                                     qos_profile_sensor_data)
            executor = SingleThreadedExecutor(context=ctx)
            executor.add_node(node)
            stop = threading.Event()
            spin = threading.Thread(target=_spin, args=(executor, stop), daemon=True)
            spin.start()
            deadline = time.monotonic() + startup_timeout
            while not samples and time.monotonic() < deadline:
                time.sleep(0.05)
            if not samples:
                raise RuntimeError('no /joint_states from the sim node')
            time.sleep(warmup)
            cpu0 = (_cpu_seconds(proc.pid), time.process_time(), len(samples))
            time.sleep(seconds)
            cpu1 = (_cpu_seconds(proc.pid), time.process_time(), len(samples))
            stop.set()
            spin.join(timeout=5.0)
        finally:
            rclpy.try_shutdown(context=ctx)
            proc.terminate()
            proc.wait(timeout=10.0)
    window = [s for s in samples if s[0] >= samples[0][0] + warmup]
    if len(window) < 2:
        raise RuntimeError('too few lockstep samples')
    wall = window[-1][0] - window[0][0]
    sim = window[-1][1] - window[0][1]
    steps = max(cpu1[2] - cpu0[2], 1)
    return {'node_rtf': sim / wall, 'node_steps_per_s': (len(window) - 1) / wall,
            'node_seconds': wall,
            'node_cpu_us_per_step': (cpu1[0] - cpu0[0]) / steps * 1e6,
            'responder_cpu_us_per_step': (cpu1[1] - cpu0[1]) / steps * 1e6}


def _cpu_seconds(pid):
    """Return user + system CPU seconds of process ``pid`` (Linux /proc)."""
    with open(f'/proc/{pid}/stat') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def _spin(executor, stop):
    while not stop.is_set():
        executor.spin_once(timeout_sec=0.05)


def run(core_seconds=10.0, node_seconds=5.0, publish_rate=500.0, node=True, lag=False):
    """Run the benchmarks; return a dict of numbers (see module docstring)."""
    out = core_rtf(core_seconds, 1.0 / publish_rate)
    if node:
        out.update(node_rtf(node_seconds, publish_rate))
    if lag:
        out['servo_lag'] = servo_lag()
    return out


def main(argv=None):
    """Print the simulator benchmark (``python -m sim_bridge.bench``)."""
    parser = argparse.ArgumentParser(prog='sim_bench', description=__doc__.split('\n')[1])
    parser.add_argument('--core-seconds', type=float, default=10.0)
    parser.add_argument('--node-seconds', type=float, default=5.0)
    parser.add_argument('--rate', type=float, default=500.0, help='publish rate (Hz)')
    parser.add_argument('--no-node', action='store_true', help='skip the node benchmark')
    parser.add_argument('--lag', action='store_true', help='also measure servo lag')
    args = parser.parse_args(argv)
    res = run(args.core_seconds, args.node_seconds, args.rate, not args.no_node, args.lag)
    print(f'sim core: real-time factor {res["core_rtf"]:.1f} '
          f'({res["core_step_us"]:.1f} us per {1e3 / args.rate:g} ms period)')
    if 'node_rtf' in res:
        print(f'sim node lockstep + trivial responder: real-time factor '
              f'{res["node_rtf"]:.2f} ({res["node_steps_per_s"]:.0f} steps/s; CPU per step: '
              f'node {res["node_cpu_us_per_step"]:.0f} us, '
              f'responder {res["responder_cpu_us_per_step"]:.0f} us)')
    for name, steps in res.get('servo_lag', {}).items():
        text = ', '.join(f'{a:.2f} rad/s: t63 {t63 * 1e3:.0f} ms, t95 {t95 * 1e3:.0f} ms'
                         for a, (t63, t95) in steps.items())
        print(f'servo lag {name}: {text}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
