"""The 7-DoF Panda end to end pieces: sim node sizes, experiment plan, controller params."""

from harness import wait_for
import numpy as np
import pytest
from sim_support import lockstep_node, LockstepDriver

from dlc_ros import robots
from dlc_ros.resources import read_params
from dlc_ros.ros import controller_params as cp
from dlc_ros.tools import collect, experiment
from dlc_ros.trajectory import shapes

PANDA = robots.get('panda')


@pytest.mark.ros
def test_sim_node_runs_the_panda_with_seven_joints(ros):
    """robot:=panda: 7 joint names at home, 7 commands move it, a 3x7 /sim/jacobian."""
    drv = LockstepDriver(ros)
    lockstep_node(ros, robot='panda')
    cmd = [0.0, 0.2, 0.0, 0.0, 0.0, 0.0, 0.5]
    states = drv.run([cmd] * 20)
    assert tuple(states[0].name) == PANDA.joint_names
    np.testing.assert_allclose(states[0].position, PANDA.home, atol=1e-9)
    moved = np.asarray(states[-1].position) - PANDA.home
    assert moved[1] > 0.002 and moved[6] > 0.005 and abs(moved[0]) < 1e-4
    jac = wait_for(lambda: drv.jacobians.last(), 5.0, '/sim/jacobian')
    assert [(d.label, d.size) for d in jac.layout.dim] == [('rows', 3), ('cols', 7)]


def test_panda_params_file_is_valid_for_the_controller():
    values = {s.name: s.default for s in cp.ALL_SPECS}
    values.update(read_params(experiment.robot_params_files('panda')[0], 'dlc_controller'))
    assert cp.check_node_values(values) == ''
    assert tuple(values['controlled_joints']) == PANDA.joint_names
    assert read_params(experiment.robot_params_files('panda')[0], 'sim') == {'robot': 'panda'}
    assert experiment.robot_params_files('ur5e') == []


def test_panda_plan_starts_at_its_home_and_stays_reachable():
    """The moved lemniscate is inside the Panda's limits, away from singularities."""
    plan = experiment.make_plan(20.0, 1, 'panda')
    np.testing.assert_allclose(plan.positions[0], PANDA.tool0_position(PANDA.home), atol=1e-9)
    offset = np.asarray(PANDA.experiment_offset)
    np.testing.assert_allclose(plan.positions[-1], shapes.PAPER_CENTRE + offset
                               + shapes.PAPER_R1, atol=1e-6)
    qs = collect.lemniscate_configurations(count=40, robot='panda')
    for q in qs:
        assert not PANDA.limit_problem(q)
        assert PANDA.tool0_position(q)[0] > 0.3  # in front of the base
        assert np.linalg.svd(PANDA.position_jacobian(q), compute_uv=False)[-1] > 0.1


def test_benchmark_roster_builds_seven_joint_controllers_for_the_panda():
    from dlc_ros.bench import roster, tracking
    q = PANDA.home

    def truth():
        return PANDA.position_jacobian(q)

    for name in ('A0_known_jacobian', 'A2_adaptive_jacobian', 'A4_broyden'):
        ctrl = roster.build(name, truth, q, robot='panda', log=lambda *_: None)
        res = ctrl.step(q, np.zeros(7), PANDA.tool0_position(q),
                        PANDA.tool0_position(q) + [0.01, 0.0, 0.0], np.zeros(3), 0.002, 0.0)
        assert res.ok and res.qdot.shape == (7,)
        # the least-norm command moves the tool towards the target
        assert (PANDA.position_jacobian(q) @ res.qdot)[0] > 0.0
    with pytest.raises(ValueError, match='UR5e workspace'):
        tracking.make_plan('circle', PANDA.tool0_position(q), offset=PANDA.experiment_offset)
