"""
SIGTERM or SIGINT to a running ``experiment`` stops its children (no orphans).

Fault: ``kill <experiment pid>`` ended the experiment at once, by Python's
default SIGTERM action, and left the recorder (and later the simulator and
the controller) running with nobody to stop them.
"""

import os
import signal
import subprocess
import sys
import time

import pytest

from dlc_ros.tools.children import child_env
from dlc_ros.tools.pretrain_cli import build_weights

pytestmark = pytest.mark.ros


def _processes_mentioning(text):
    """Return the pids of live processes whose command line contains ``text``."""
    pids = []
    for entry in os.listdir('/proc'):
        if not entry.isdigit():
            continue
        try:
            with open(f'/proc/{entry}/cmdline', 'rb') as stream:
                cmd = stream.read().replace(b'\0', b' ').decode(errors='replace')
        except OSError:
            continue
        if text in cmd:
            pids.append(int(entry))
    return pids


@pytest.fixture(scope='module')
def weights(tmp_path_factory):
    path = str(tmp_path_factory.mktemp('weights') / 'small.npz')
    build_weights(path, samples=300, epochs=5, log=lambda text: None)
    return path


@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGINT])
def test_a_signal_stops_every_child(tmp_path, weights, sig, ros_domain):
    out = tmp_path / f'run_{sig.name}'
    proc = subprocess.Popen(
        [sys.executable, '-m', 'dlc_ros.tools.experiment', '--variant', 'tracking',
         '--laps', '1', '--weights', weights, '--out', str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=child_env(), text=True)
    try:
        sim_log = out / 'tracking' / 'logs' / 'sim.log'
        deadline = time.monotonic() + 120.0
        while not sim_log.exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.2)
        assert sim_log.exists(), 'the simulator never started'
        children = [p for p in _processes_mentioning(str(out)) if p != proc.pid]
        assert children, 'no child process found for the run'
        proc.send_signal(sig)
        output, _ = proc.communicate(timeout=90.0)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, output[-2000:]
    assert 'interrupted' in output
    time.sleep(0.5)
    left = [p for p in _processes_mentioning(str(out)) if p != proc.pid]
    assert not left, f'children left running: {left}'
