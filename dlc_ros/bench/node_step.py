"""
In-process CPU time of the controller's and the simulator's per-step callbacks.

::

    python -m dlc_ros.bench.node_step [--steps N]

No DDS traffic is timed: a ``ControllerNode`` (tracking variant,
pre-trained weights, the pipeline suite's trajectory) gets each simulated
pose and joint state as the serialized bytes its raw subscriptions take
(dlc_ros.ros.cdr), and a lockstep ``SimNode`` gets serialized commands;
nothing subscribes to their outputs.  Prints the thread CPU time per step
of each, the controller's split (core step, publishing, the rest), what a
full garbage collection costs and the collections seen, without and with
``freeze_heap``, and the CPU time of one idle ``spin_once`` of the
controller node under rclpy's SingleThreadedExecutor and the LeanExecutor.  What
docs/realtime.md quotes as the nodes' own Python cost per step; the DDS
writes to matched readers come on top (benchmark pipeline).
"""

import argparse
import gc
import sys
import time


def _controller(steps, freeze):
    import numpy as np
    import rclpy
    from rclpy.parameter import Parameter
    from dlc_ros.bench.pretrained import pretrained_weights
    from dlc_ros.core.config import ControllerConfig
    from dlc_ros.nodes.controller_node import ControllerNode
    from dlc_ros.nodes.trajectory_node import build_plan, SPECS
    from dlc_ros.ros import cdr, conversions as cv
    from dlc_ros.ros.spin import freeze_heap
    from dlc_ros.trajectory import shapes
    from sim_bridge.sim_core import ArmSim
    weights = pretrained_weights(ControllerConfig.tracking(), log=lambda *a: None)
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx)
    node = ControllerNode(context=ctx, parameter_overrides=[
        Parameter('weights_file', value=weights), Parameter('variant', value='tracking'),
        Parameter('kp_initial', value=10.0), Parameter('kp_final', value=10.0)])
    p = {s.name: s.default for s in SPECS}
    p.update(kind='lemniscate', laps=10, use_start_position=True,
             start_position=[float(v) for v in shapes.PAPER_HOME_POSITION],
             start_duration=8.0)
    times, pos, vel, _ = build_plan(p)
    sim = ArmSim(control_period=0.002)
    js, pose = cdr.JointStateTemplate(sim.joint_names), cdr.pose_stamped('base')
    period = 2_000_000

    def feed():
        for s in sim.pose_samples:
            sec, nsec = divmod(s.stamp_step * period, 1_000_000_000)
            node.io._on_pose_raw(pose.fill((*s.position, *s.quaternion), sec, nsec))
        sec, nsec = divmod(sim.step_count * period, 1_000_000_000)
        node.io._on_joint_state_raw(js.fill(sec, nsec, sim.measured_q.tolist(),
                                            sim.qdot.tolist(), sim.effort.tolist()))
        sim.set_velocity_command(np.asarray(node.io.last_command or np.zeros(6)))
        sim.step()

    for _ in range(3):
        feed()
    node.on_trajectory(cv.trajectory_msg(times, pos, vel))
    for _ in range(200):
        feed()
    parts = {'core step': 0.0, 'publishing (command, diagnostics, markers)': 0.0}

    def timed(obj, name, key):
        fn = getattr(obj, name)

        def wrapper(*args, **kwargs):
            t0 = time.thread_time()
            try:
                return fn(*args, **kwargs)
            finally:
                parts[key] += time.thread_time() - t0
        setattr(obj, name, wrapper)
    timed(node.core, 'step', 'core step')
    timed(node.io, 'publish_step', 'publishing (command, diagnostics, markers)')
    gc.unfreeze()  # (accepting the trajectory froze the heap)
    gc.collect()
    t0 = time.thread_time()
    gc.collect()   # what one full collection costs the running node (CPU)
    full = time.thread_time() - t0
    if freeze:
        freeze_heap()
        t0 = time.thread_time()
        gc.collect()
        full = time.thread_time() - t0
    gcs = _GcWatch()
    t0 = time.thread_time()
    for _ in range(steps):
        feed()
    total = time.thread_time() - t0
    gcs.stop()
    t0 = time.thread_time()   # the simulator part of feed(), to subtract
    for _ in range(steps):
        for s in sim.pose_samples:
            pose.fill((*s.position, *s.quaternion), 0, 0)
        js.fill(0, 0, sim.measured_q.tolist(), sim.qdot.tolist(), sim.effort.tolist())
        sim.set_velocity_command(np.zeros(6))
        sim.step()
    total -= time.thread_time() - t0
    status = node.board.status
    node.destroy_node()
    rclpy.try_shutdown(context=ctx)
    return (total / steps, {k: v / steps for k, v in parts.items()},
            f'a full collection {full * 1e3:.1f} ms of CPU; {gcs.text(steps)}', status)


def _sim(steps):
    import rclpy
    from rclpy.parameter import Parameter
    from dlc_ros.ros import cdr
    from sim_bridge.sim_node import SimNode
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx)
    node = SimNode(context=ctx, parameter_overrides=[Parameter('mode', value='lockstep')])
    cmd = cdr.float64_multi_array(node.sim.num_joints).fill([0.01] * node.sim.num_joints)
    for _ in range(200):
        node._on_command(cmd)
    t0 = time.thread_time()
    for _ in range(steps):
        node._on_command(cmd)
    per = (time.thread_time() - t0) / steps
    node.destroy_node()
    rclpy.try_shutdown(context=ctx)
    return per


def _idle_spin(kinds, spins=2000):
    """Return {executor kind: CPU s of one spin_once(0) of an idle controller node}."""
    import rclpy
    from dlc_ros.nodes.controller_node import ControllerNode
    from dlc_ros.ros.executors import make_executor
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx)
    node = ControllerNode(context=ctx)
    out = {}
    for kind in kinds:
        ex = make_executor(kind, context=ctx)
        ex.add_node(node)
        for _ in range(50):
            ex.spin_once(timeout_sec=0.0)
        t0 = time.thread_time()
        for _ in range(spins):
            ex.spin_once(timeout_sec=0.0)
        out[kind] = (time.thread_time() - t0) / spins
        ex.remove_node(node)
        ex.shutdown(timeout_sec=1.0)
    node.destroy_node()
    rclpy.try_shutdown(context=ctx)
    return out


class _GcWatch:
    """Count the garbage collections (per generation) and their longest pause."""

    def __init__(self):
        self.seen = {}
        self._t = None
        gc.callbacks.append(self._cb)

    def _cb(self, phase, info):
        if phase == 'start':
            self._t = time.perf_counter()
            return
        n, longest = self.seen.get(info['generation'], (0, 0.0))
        self.seen[info['generation']] = (n + 1, max(longest, time.perf_counter() - self._t))

    def stop(self):
        gc.callbacks.remove(self._cb)

    def text(self, steps):
        if not self.seen:
            return f'no collection in {steps} steps'
        return ', '.join(f'gen {g}: {n} in {steps} steps, longest {t * 1e3:.1f} ms'
                         for g, (n, t) in sorted(self.seen.items()))


def main(argv=None):
    """Print the in-process CPU time per step of the controller and the simulator."""
    parser = argparse.ArgumentParser(prog='node_step', description=__doc__.split('\n\n')[0])
    parser.add_argument('--steps', type=int, default=3000)
    args = parser.parse_args(argv)
    import os
    print(f'load average {os.getloadavg()[0]:.2f}')
    for freeze in (False, True):
        per, parts, gcs, status = _controller(args.steps, freeze)
        split = ', '.join(f'{k} {v * 1e6:.0f} us' for k, v in parts.items())
        print(f'controller{" (heap frozen)" if freeze else ""}: {per * 1e6:.0f} us CPU per '
              f'step ({split}); {gcs}; status {status[0].value} {status[1]!r}')
    print(f'simulator (lockstep command -> step -> publish): {_sim(args.steps) * 1e6:.0f} us '
          'CPU per step')
    spins = _idle_spin(('single', 'lean'))
    print('one idle spin_once of the controller node: '
          + ', '.join(f'{k} {v * 1e6:.0f} us CPU' for k, v in spins.items()))
    print(f'load average {os.getloadavg()[0]:.2f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
