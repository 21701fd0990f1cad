"""Bad commands are dropped whole, reported on /diagnostics, the last good one held."""

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from harness import Collector, wait_for
import numpy as np
from sim_support import LockstepDriver, lockstep_node

GOOD = [0.2, -0.1, 0.15, 0.0, 0.0, 0.1]


def _wait_warn(diags, text):
    """Wait for a WARN /diagnostics status whose message mentions ``text``; return it."""
    def warned():
        for msg in diags.all():
            st = msg.status[0]
            if st.level == DiagnosticStatus.WARN and text in st.message:
                return st
        return None
    return wait_for(warned, 10.0, f'WARN diagnostics mentioning {text!r}')


def test_bad_commands_dropped_and_reported(ros, capfd):
    """Invalid (NaN, wrong length) commands: the node keeps stepping with the last good one."""
    driver = LockstepDriver(ros)
    diags = Collector()
    driver.probe.create_subscription(DiagnosticArray, '/diagnostics', diags, 10)
    node = lockstep_node(ros)
    driver.run([GOOD] * 20)
    wait_for(lambda: any(m.status[0].level == DiagnosticStatus.OK for m in diags.all()),
             10.0, 'an OK diagnostics message')
    bad = [[0.5, float('nan'), 0, 0, 0, 0], [0.5] * 5, [0.5] * 7,
           [float('inf'), 0, 0, 0, 0, 0], []]
    for k, cmd in enumerate(bad):
        driver.send(cmd)  # lockstep still advances one period, holding GOOD
        driver.state_at(21 + k)
    np.testing.assert_allclose(node.sim.command, GOOD)
    driver.send(GOOD)
    last = driver.state_at(21 + len(bad))
    np.testing.assert_allclose(last.velocity, GOOD, atol=0.01)
    assert node._counts['dropped'] == len(bad)

    status = _wait_warn(diags, 'invalid command')
    values = {kv.key: kv.value for kv in status.values}
    assert int(values['commands_dropped' if 'commands_dropped' in values else 'dropped']) >= 1
    # logged at the level /diagnostics reports
    logged = [ln for ln in capfd.readouterr().err.splitlines() if 'dropped command' in ln]
    assert logged and all(ln.startswith('[WARN]') for ln in logged), logged


def test_command_timeout_is_on_by_default_and_zeroes_velocity(ros):
    """Silence for command_timeout zeroes the command (default on, as the UR driver)."""
    driver = LockstepDriver(ros)
    diags = Collector()
    driver.probe.create_subscription(DiagnosticArray, '/diagnostics', diags, 10)
    node = lockstep_node(ros, command_timeout=0.02, lockstep_timeout=0.005)
    assert node.p['command_timeout_enabled'] is True
    driver.run([GOOD] * 5)
    np.testing.assert_allclose(node.sim.command, GOOD)
    # No more commands: lockstep timeouts advance time until the command timeout.
    wait_for(lambda: not np.any(node.sim.command), 10.0, 'command zeroed by timeout')
    assert node.sim.step_count >= 5 + 10
    wait_for(lambda: any('command timeout' in m.status[0].message for m in diags.all()),
             10.0, 'diagnostics reporting the command timeout')


def test_command_timeout_can_be_switched_off(ros):
    """command_timeout_enabled false: the last command is held through silence."""
    driver = LockstepDriver(ros)
    node = lockstep_node(ros, command_timeout_enabled=False, command_timeout=0.02,
                         lockstep_timeout=0.005)
    driver.run([GOOD] * 5)
    wait_for(lambda: node.sim.step_count >= 5 + 20, 10.0, 'lockstep timeouts advancing')
    np.testing.assert_allclose(node.sim.command, GOOD)


def test_clamped_commands_are_reported(ros):
    """A command beyond pi rad/s is clamped, counted and named on /diagnostics (WARN)."""
    driver = LockstepDriver(ros)
    diags = Collector()
    driver.probe.create_subscription(DiagnosticArray, '/diagnostics', diags, 10)
    node = lockstep_node(ros)
    fast = [0.0, 0.0, 6.4, 0.0, 0.0, 0.0]
    driver.run([GOOD, fast, fast])
    np.testing.assert_allclose(node.sim.command, [0.0, 0.0, np.pi, 0.0, 0.0, 0.0])
    assert node._counts['clamped_commands'] == 2

    status = _wait_warn(diags, 'clamped')
    assert '6.4 rad/s on elbow_joint' in status.message, status.message
    values = {kv.key: kv.value for kv in status.values}
    assert int(values['clamped_commands']) == 2
    # a command within the limit is not counted
    driver.send(GOOD)
    driver.state_at(4)
    assert node._counts['clamped_commands'] == 2


def test_realtime_ticks_step_one_period_each_however_late_the_first_came(monkeypatch):
    """A tick less late than the first one still steps its own period (no 0-then-2 pairs)."""
    import rclpy
    from rclpy.parameter import Parameter
    import sim_bridge.sim_node as sim_node
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx)
    try:
        node = sim_node.SimNode(context=ctx, parameter_overrides=[
            Parameter('mode', value='realtime'), Parameter('publish_rate', value=500.0)])
        published = []
        monkeypatch.setattr(node, '_publish_state', lambda: published.append(node.sim.step_count))
        start = node.sim.step_count
        # the first tick 0.4 ms late, the next ones 0.05-0.3 ms late, one 1.2 ms late
        late = [0.0004, 0.00005, 0.0003, 0.0001, 0.0012, 0.0002, 0.0001]
        for k, d in enumerate(late):
            monkeypatch.setattr(sim_node.time, 'monotonic', lambda k=k, d=d: 100.0 + k * 0.002 + d)
            node._on_realtime_tick()
        assert published == [start + k + 1 for k in range(len(late))]
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
