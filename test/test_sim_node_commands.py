"""Bad commands are dropped whole, reported on /diagnostics, the last good one held."""

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from harness import Collector, wait_for
import numpy as np
from sim_support import LockstepDriver, lockstep_node

GOOD = [0.2, -0.1, 0.15, 0.0, 0.0, 0.1]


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

    def warned():
        for msg in diags.all():
            st = msg.status[0]
            if st.level == DiagnosticStatus.WARN and 'invalid command' in st.message:
                return st
        return None

    status = wait_for(warned, 10.0, 'WARN diagnostics about dropped commands')
    values = {kv.key: kv.value for kv in status.values}
    assert int(values['commands_dropped' if 'commands_dropped' in values else 'dropped']) >= 1
    # logged at the level /diagnostics reports
    logged = [ln for ln in capfd.readouterr().err.splitlines() if 'dropped command' in ln]
    assert logged and all(ln.startswith('[WARN]') for ln in logged), logged


def test_optional_command_timeout_zeroes_velocity(ros):
    """With command_timeout_enabled, silence for command_timeout zeroes the command."""
    driver = LockstepDriver(ros)
    diags = Collector()
    driver.probe.create_subscription(DiagnosticArray, '/diagnostics', diags, 10)
    node = lockstep_node(ros, command_timeout_enabled=True, command_timeout=0.02,
                         lockstep_timeout=0.005)
    driver.run([GOOD] * 5)
    np.testing.assert_allclose(node.sim.command, GOOD)
    # No more commands: lockstep timeouts advance time until the command timeout.
    wait_for(lambda: not np.any(node.sim.command), 10.0, 'command zeroed by timeout')
    assert node.sim.step_count >= 5 + 10
    wait_for(lambda: any('command timeout' in m.status[0].message for m in diags.all()),
             10.0, 'diagnostics reporting the command timeout')
