"""
Partitions and a bad link between the simulator's and the controller's hosts (faults N1-N5).

Two network namespaces joined by a veth pair (``dlc_ros.tools.two_hosts``):
the realtime simulator (100 Hz, command timeout 0.1 s) and a recorder of
what the simulator side sees in one, the controller (joint-state and pose
watchdog 0.5 s, learning on with the experiment's tracking settings) and a
probe in the other, discovery over the link
(ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET, UDPv4 only).  ``netns_scenario.py``
runs the cases one after the other while a slow 2 cm circle is tracked,
then tracks it for 20 s more, and writes what it measured; the tests below
check it, and the simulator side from its recording.  Skipped, with the
reason, where namespaces cannot be created.  About 2.5 min.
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
#: measured bounds (2 loaded cores, 2026-12-17, learning on, 3 runs with main's gains and 2
#: with the earlier alpha 4, beta 0.1; docs/faults.md N1-N5): s from the link's return to
#: |dx| < 3 mm for 0.5 s after a watchdog recovery (the probe's re-send included; 0.9-2.6 s,
#: up to 9.7 s when ip itself took seconds) and when the trajectory went on (0.001-0.05 s;
#: 3.2 s once, when the controller's host re-resolved the simulator's address after its
#: interface came back up: ARP retransmits after 1 s, the commands waited that long)
RECOVERY_BOUND, RESUME_BOUND = 15.0, 4.0
#: largest |dx| from the link's return until tracking again, mm (0.06-3.2 measured, 16.3
#: in the ARP case; 19-40 while the simulator's reliable command reader held every newer
#: command back until a lost one was repaired)
TRANSIENT_BOUND = 25.0
#: s from the link's return to the simulator's first new command (its /diagnostics count,
#: 0.1 s resolution): 0.00-0.09 measured, 0.93 in the ARP case; 1.1-2.1 s with the
#: held-back commands (and 7 s without any during the flapping)
COMMAND_BACK_BOUND = 1.5
#: learned Jacobian's relative error ||J_hat - J|| / ||J|| after each case and at the end
#: (0.015-0.175 measured, 0.015-0.070 with the earlier gains; 0.38-0.47 after the flapping
#: when the controller learned while its commands were held back); the largest |dx| in the
#: 20 s after the last case, mm (0.5-6.1 measured, 3.1 with the weights frozen)
JACOBIAN_BOUND, HOLD_ERROR_BOUND = 0.25, 8.0


@pytest.fixture(scope='module')
def scenario(home_weights, tmp_path_factory, ros_domain):
    """Run every case once; return (scenario.json dict, sim-side recording, out dir)."""
    reason = two_hosts.available(f'dlcnp{os.getpid() % 100000}')
    if reason:
        pytest.skip(reason)
    out = str(tmp_path_factory.mktemp('network'))
    name = f'dlcnet{os.getpid() % 100000}'  # another run of the test may hold 'dlcnet...'
    with two_hosts.TwoHosts(name) as hosts:
        env = hosts.env(two_hosts.CTL)
        env['ROS_DOMAIN_ID'] = str(ros_domain)
        env['PYTHONPATH'] = os.pathsep.join([os.path.dirname(HERE), env.get('PYTHONPATH', '')])
        cmd = [*hosts.prefix(two_hosts.CTL), sys.executable,
               os.path.join(HERE, 'netns_scenario.py'), '--name', name,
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


def _first_command_after(recording, wall_up):
    """Return s from ``wall_up`` to the simulator's next counted command (its diagnostics)."""
    from diagnostic_msgs.msg import DiagnosticArray
    rows = []
    for m in recording.messages:
        if m.topic == '/diagnostics' and m.log_time * 1e-9 >= wall_up - 0.2:
            for st in deserialize_message(m.data, DiagnosticArray).status:
                values = {kv.key: kv.value for kv in st.values}
                if st.name.startswith('sim') and 'commands' in values:
                    rows.append((m.log_time * 1e-9, int(values['commands'])))
    for (_, n0), (t1, n1) in zip(rows, rows[1:]):
        if n1 > n0 and t1 >= wall_up:
            return t1 - wall_up
    return None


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
            # ... and a zero was the last word: states that came before the cut can still
            # be stepped late on a loaded executor (up to 2.7 s seen), never 5 s late
            assert case['last_published_is_zero'], case['last_published']
        # the arm stood still (settled) for the rest of the outage
        # from when ip had cut the link (it can take a second or more under load)
        _, speed = _sim_side(recording, case['wall_cut'] + COMMAND_TIMEOUT + 0.5,
                             case['wall_up'])
        assert speed is not None and speed < 1e-3, speed
    assert case['states_back_s'] < 5.0
    _assert_recovered(case, recording)


def _assert_recovered(case, recording):
    """Tracking again within the measured bound, without learning the outage's error."""
    # commands cross the link again at once (none is held back for a lost one)
    back = _first_command_after(recording, case['wall_up'])
    assert back is not None and back < COMMAND_BACK_BOUND, back
    if case['watchdog_fired']:
        # the clock moved on: the trajectory was dropped and the probe sent it again
        assert case['resent']
        assert case['tracking_again_s'] < RECOVERY_BOUND
    else:
        # the trajectory went on: the arm, stopped by the command timeout, catches up
        assert not case['resent']
        assert case['tracking_again_s'] < RESUME_BOUND
    assert case['max_error_after_mm'] < TRANSIENT_BOUND
    # learning went on through the outage without losing the Jacobian
    assert case['jacobian_error_after'] < JACOBIAN_BOUND


def test_link_back_with_mtu_576(scenario):
    case = _case(scenario, 'mtu_576')
    print(json.dumps(case))
    assert case['trajectory_over_small_mtu_accepted']
    _assert_recovered(case, scenario[1])


def test_link_flapping_20_times_in_5_s(scenario):
    case = _case(scenario, 'flap_20x')
    print(json.dumps(case))
    assert 4.5 < case['outage_s'] < 20.0  # ip itself took up to 16 s under load
    assert case['states_back_s'] < 5.0
    _assert_recovered(case, scenario[1])


def test_tracking_holds_after_the_faults_learning_on(scenario):
    result = scenario[0]
    assert result['learning']['learning_enabled']
    hold = result['hold']
    print(json.dumps(hold), result.get('hold_jacobian_error'))
    # the circle is still tracked after the faults and the learning has not drifted
    assert hold['max_error_mm'] < HOLD_ERROR_BOUND
    assert hold['jacobian_error'] < JACOBIAN_BOUND
