"""
Lockstep runs are identical, on one host and across two (issue 17 items 1 and 4).

A shortened ``experiment --variant tracking --laps 1`` (lap period 8 s
instead of 20; everything else as the real run: pre-trained weights, sim,
controller and recorder as child processes, 500 Hz) runs twice on one host
with the same weights: every recorded message of every contract topic but
/diagnostics must be byte for byte the same, per stamp (``dlc_ros.recording.compare``).
Then the same experiment runs across two network namespaces joined by a veth
pair (simulator on one host; controller, recorder and the experiment's node
on the other; ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET, UDPv4 only): its
recording must equal the one-host run's, and the link must have carried the
traffic.  Skipped, with the reason, where namespaces cannot be created.
"""

import json
import os

import pytest

from dlc_ros.recording.compare import compare, payloads
from dlc_ros.tools import experiment, two_hosts
from dlc_ros.tools.pretrain_cli import build_weights

pytestmark = [pytest.mark.ros, pytest.mark.slow]
ARGS = ['--variant', 'tracking', '--laps', '1', '--period', '8']


@pytest.fixture(scope='module')
def weights(tmp_path_factory):
    """Pre-trained weights shared by every run."""
    path = str(tmp_path_factory.mktemp('det') / 'pretrained.npz')
    build_weights(path, log=lambda text: None)
    return path


def _mcap(out):
    return os.path.join(out, 'tracking', 'run.mcap')


@pytest.fixture(scope='module')
def one_host(weights, tmp_path_factory, ros_domain):
    """Two one-host runs; return their run folders."""
    outs = []
    for i in range(2):
        out = str(tmp_path_factory.mktemp(f'one_host_{i}'))
        assert experiment.main([*ARGS, '--weights', weights, '--out', out]) == 0, out
        outs.append(out)
    return outs


def _wall_clock_counters(out):
    """Return the last /diagnostics counters that only a wall-clock timeout changes."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message
    keys = ('lockstep_timeouts', 'watchdog_zeros', 'reanswered_states', 'command_timeouts')
    found = {}
    for _, data in payloads(_mcap(out), ['/diagnostics'])['/diagnostics']:
        for st in deserialize_message(data, DiagnosticArray).status:
            found.update({f'{st.name.split(":")[0]}.{kv.key}': kv.value for kv in st.values
                          if kv.key in keys})
    return found


def _recorder_lines(out):
    """Return the recorder's end-of-run lines (drained backlog, counts of the loop topics)."""
    path = os.path.join(out, 'tracking', 'logs', 'recorder.log')
    if not os.path.exists(path):
        return []
    with open(path, encoding='utf-8', errors='replace') as f:
        return [line.rstrip() for line in f if 'queued' in line or 'not acknowledged' in line
                or line.lstrip().startswith(('/joint_states', '/forward_velocity'))]


def _assert_identical(a, b):
    result = compare(_mcap(a), _mcap(b))
    for topic, (na, nb, diff) in result.items():
        print(f'{topic}: {na} / {nb}: {diff or "identical"}')
    for out in (a, b):
        print(f'{out}: {_recorder_lines(out)}')
    assert result['/joint_states'][0] > 10000  # the whole run, 500 Hz
    differ = {t: r for t, r in result.items() if r[2] is not None}
    assert not differ, (f'{differ}; wall-clock counters {_wall_clock_counters(a)} vs '
                        f'{_wall_clock_counters(b)}')


def test_two_lockstep_runs_record_identical_messages(one_host):
    _assert_identical(*one_host)


@pytest.fixture(scope='module')
def hosts():
    """Create the two namespaces (skip with the reason when they cannot be made here)."""
    reason = two_hosts.available(f'dlcdp{os.getpid() % 100000}')
    if reason:
        pytest.skip(reason)
    # names of this process: another run of the test may hold 'dlcdet...' meanwhile
    with two_hosts.TwoHosts(f'dlcdet{os.getpid() % 100000}') as h:
        yield h


def test_experiment_across_two_hosts_equals_one_host(one_host, weights, hosts,
                                                     tmp_path_factory):
    out = str(tmp_path_factory.mktemp('two_hosts'))
    before = hosts.counters()
    rc = two_hosts.run_experiment(hosts, [*ARGS, '--weights', weights, '--out', out])
    after = hosts.counters()
    assert rc == 0, out
    received = after['rx_bytes'] - before['rx_bytes']
    print(f'controller host received {received} bytes over the veth')
    assert received > 5_000_000  # ~14000 states, poses, Jacobians and clocks of the sim
    # the simulator really ran on the other host
    with open(os.path.join(out, 'tracking', 'logs', 'sim.log'), encoding='utf-8') as f:
        assert f.readline().startswith(f'$ ip netns exec {hosts.ns[two_hosts.SIM]} ')
    with open(os.path.join(out, 'summary.json'), encoding='utf-8') as f:
        across = json.load(f)['variants'][0]['last_lap']
    with open(os.path.join(one_host[0], 'summary.json'), encoding='utf-8') as f:
        local = json.load(f)['variants'][0]['last_lap']
    print(f'last lap RMS |dx|: one host {local["rms_norm"] * 1e3:.4f} mm, two hosts '
          f'{across["rms_norm"] * 1e3:.4f} mm')
    _assert_identical(one_host[0], out)
