"""Executables stop cleanly on SIGINT/SIGTERM, repeatedly (dlc_ros.ros.spin)."""

import signal

import pytest

from harness import NodeProcess, wait_for


@pytest.mark.ros
@pytest.mark.parametrize('module', ['dlc_ros.nodes.controller_node', 'sim_bridge.sim_node',
                                    'dlc_ros.nodes.trajectory_node'])
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_node_exits_zero_on_signal(tmp_path, module, sig):
    # Several starts per case: the shutdown race this guards against is intermittent.
    for i in range(3):
        log = tmp_path / f'{i}.log'
        proc = NodeProcess(module, log_path=log)
        wait_for(lambda: log.exists() and b'[INFO]' in log.read_bytes(), 30.0,
                 f'{module} to start')
        rc = proc.stop(sig=sig)
        assert rc == 0, f'{module} exit {rc} on {sig.name}:\n{log.read_text()}'
