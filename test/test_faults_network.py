"""
Partitions and a bad link between the simulator's and the controller's hosts (faults N1-N5).

Two network namespaces joined by a veth pair (``dlc_ros.tools.two_hosts``):
the realtime simulator (100 Hz, command timeout 0.1 s) and a recorder of
what the simulator side sees in one, the controller (joint-state and pose
watchdog 0.5 s) and a probe in the other, discovery over the link
(ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET, UDPv4 only).  ``netns_scenario.py``
runs the cases one after the other while a slow 2 cm circle is tracked and
writes what it measured; the tests below check it, and the simulator side
from its recording.  Skipped, with the reason, where namespaces cannot be
created.  About 1.5 min.
"""

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from rclpy.serialization import deserialize_message

from dlc_ros.recording.reader import read_recording
from dlc_ros.tools import two_hosts

pytestmark = [pytest.mark.ros, pytest.mark.slow]
pytest_plugins = ('faults_support',)  # fixture home_weights

HERE = os.path.dirname(os.path.abspath(__file__))
COMMAND_TIMEOUT = 0.1  # s, the simulator's in the scenario
WATCHDOG = 0.5  # s, the controller's joint_state_timeout in the scenario
#: measured bound (s from the link's return to |dx| < 3 mm for 0.5 s, re-send included);
#: measured on 2 loaded cores 2026-12-15: see docs/faults.md N1-N5
RECOVERY_BOUND = 15.0


@pytest.fixture(scope='module')
def scenario(home_weights, tmp_path_factory, ros_domain):
    """Run every case once; return (scenario.json dict, sim-side recording, out dir)."""
    reason = two_hosts.available('dlcnetprobe')
    if reason:
        pytest.skip(reason)
    out = str(tmp_path_factory.mktemp('network'))
    with two_hosts.TwoHosts('dlcnet') as hosts:
        env = hosts.env(two_hosts.CTL)
        env['ROS_DOMAIN_ID'] = str(ros_domain)
        env['PYTHONPATH'] = os.pathsep.join([os.path.dirname(HERE), env.get('PYTHONPATH', '')])
        cmd = [*hosts.prefix(two_hosts.CTL), sys.executable,
               os.path.join(HERE, 'netns_scenario.py'), '--name', 'dlcnet',
               '--weights', home_weights, '--out', out]
        with open(os.path.join(out, 'scenario.log'), 'w', encoding='utf-8') as log:
            subprocess.run(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, timeout=600)
    with open(os.path.join(out, 'scenario.json'), encoding='utf-8') as f:
        result = json.load(f)
    print(json.dumps(result, indent=1))
    assert result['error'] is None, f'{result["error"]} (log {out}/scenario.log)'
    return result, read_recording(os.path.join(out, 'sim_side.mcap')), out


def _case(scenario, name):
    return next(c for c in scenario[0]['cases'] if c['name'] == name)


def _sim_side(recording, t0, t1):
    """Return (command_timeouts counter increase, max |qdot| of the states) in wall [t0, t1]."""
    from diagnostic_msgs.msg import DiagnosticArray
    from sensor_msgs.msg import JointState
    counts, speeds = [], []
    for m in recording.messages:
        t = m.log_time * 1e-9
        if m.topic == '/diagnostics' and t0 - 1.0 <= t <= t1 + 1.0:
            for st in deserialize_message(m.data, DiagnosticArray).status:
                values = {kv.key: kv.value for kv in st.values}
                if st.name.startswith('sim') and 'command_timeouts' in values:
                    counts.append(int(values['command_timeouts']))
        elif m.topic == '/joint_states' and t0 <= t <= t1:
            speeds.append(np.max(np.abs(deserialize_message(m.data, JointState).velocity)))
    return (max(counts) - min(counts) if counts else 0), (max(speeds) if speeds else None)


def test_the_traffic_crossed_the_link(scenario):
    result = scenario[0]
    assert result['link_rx_bytes'] > 1_000_000
    assert result['commands_safe'] and result['sim_alive']


@pytest.mark.parametrize('name', ['cut_0.2s', 'cut_2s', 'cut_10s'])
def test_link_down_zero_command_sim_stops_both_recover(scenario, name):
    case = _case(scenario, name)
    print(json.dumps(case))
    _, recording, _ = scenario
    timeouts, _ = _sim_side(recording, case['wall_down'], case['wall_up'])
    # the simulator's command timeout zeroed the arm: no command crossed the cut link
    assert timeouts >= 1
    if case['value'] > WATCHDOG + 0.5:
        # the watchdog zeroed the command during the outage (timed at publication)
        assert case['watchdog_fired'] and case['watchdog_zero_published']
        if case['value'] >= 5.0:
            # ... and was the last word: states that came before the cut can still be
            # stepped late on a loaded executor (up to 2.7 s seen), never 5 s late
            assert case['last_published_is_watchdog_zero']
        # the arm stood still (settled) for the rest of the outage
        _, speed = _sim_side(recording, case['wall_down'] + COMMAND_TIMEOUT + 0.5,
                             case['wall_up'])
        assert speed is not None and speed < 1e-3, speed
    assert case['states_back_s'] < 5.0
    assert case['tracking_again_s'] < RECOVERY_BOUND


def test_link_back_with_mtu_576(scenario):
    case = _case(scenario, 'mtu_576')
    print(json.dumps(case))
    assert case['trajectory_over_small_mtu_accepted']
    assert case['tracking_again_s'] < RECOVERY_BOUND


def test_link_flapping_20_times_in_5_s(scenario):
    case = _case(scenario, 'flap_20x')
    print(json.dumps(case))
    assert 4.5 < case['outage_s'] < 15.0
    assert case['states_back_s'] < 5.0
    assert case['tracking_again_s'] < RECOVERY_BOUND
