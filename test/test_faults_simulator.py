"""
Faults at the simulator while a trajectory runs (docs/faults.md, rows S1-S4).

Wrong-size and non-finite commands are dropped whole by the simulator (held
last valid command, WARN); pose loss and pose delay (simulator options) are
survived by the controller without unsafe commands.
"""

import math

from harness import wait_for
import numpy as np
import pytest
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray

pytestmark = pytest.mark.ros
pytest_plugins = ('faults_support',)  # fixtures make_loop, home_weights


@pytest.mark.parametrize('data', [[0.1] * 5, [0.1] * 7, [],
                                  [0.1, math.nan, 0, 0, 0, 0], [math.inf, 0, 0, 0, 0, 0]],
                         ids=['5', '7', 'empty', 'nan', 'inf'])
def test_bad_command_dropped_by_simulator(make_loop, data):
    loop = make_loop()
    loop.send_move(duration=2.0)
    loop.tracking()
    sim = loop.sim
    n = len(loop.diag)
    loop.cmd_pub.publish(Float64MultiArray(data=data))
    wait_for(lambda: sim._counts['dropped'] == 1, 30.0, 'the command dropped')
    assert np.all(np.isfinite(sim.sim.command))
    loop.wait_diag('sim', 'WARN', 'invalid command', after=n)
    steps = loop.ctrl.board.counter('steps')
    wait_for(lambda: loop.ctrl.board.counter('steps') > steps + 10, 30.0, 'the loop going on')
    assert np.all(np.isfinite(sim.sim.q))
    # the injected message is the only invalid one on the topic
    assert len(loop.commands.violations()) == 1


def test_pose_loss_is_bridged_by_the_last_pose(make_loop):
    """30 % of the poses lost: steps use the latest pose (one period old), tracking holds."""
    loop = make_loop(sim=dict(pose_drop_probability=0.3))
    loop.send_move(offset=(0.0, 0.0, 0.01), duration=1.0)
    loop.tracking()
    loop.run_for(1.5)
    assert loop.sim._counts['pose_dropped'] > 10
    err = loop.errors.last().vector
    assert np.linalg.norm([err.x, err.y, err.z]) < 1e-3
    assert loop.ctrl.board.status[0] != 'ERROR'
    loop.assert_commands_safe()


def test_pose_delay_is_survived_and_removal_recovers(make_loop):
    """A 5-period pose delay (stamps look fresh, so it cannot be detected) stays safe."""
    loop = make_loop(sim=dict(pose_delay_steps=5))
    loop.send_move(offset=(0.0, 0.0, 0.01), duration=1.0)
    loop.tracking()
    loop.run_for(1.5)
    assert loop.ctrl.board.status[0] != 'ERROR'
    loop.assert_commands_safe()
    loop.sim.set_parameters([Parameter('pose_delay_steps', value=0)])
    loop.run_for(0.5)
    err = loop.errors.last().vector
    assert np.linalg.norm([err.x, err.y, err.z]) < 1e-3
    loop.assert_commands_safe()
