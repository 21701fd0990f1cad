"""
The paper's qualitative results (Section 4), end to end over ROS 2 in lockstep.

One pre-training near home (module fixture), then the ``experiment``
pipeline (sim, controller, recorder as child processes, report) for both
variants with learning (3 laps of T = 20 s, as the default run) and with the
same pre-trained weights frozen (1 lap: frozen laps repeat exactly).

Honest note on the region variant: region control (eq16) deliberately stops
correcting inside the bound b (the region error is zero there), so its RMS
|dx| has a floor of about b per axis (~1.5 mm in norm), and the frozen
network's ~3 mm cannot fall 3x. The 3x RMS criterion of issue 7 is therefore
asserted for tracking control; for region control the test asserts what the
region law is for: with learning >= 95 % of the last lap is within 2b on
every axis, while the same network frozen stays outside that (measured
2026-12-13: 100 % vs 32 %), and the RMS improves.
"""

import json
import os

import pytest

from dlc_ros.tools import experiment
from dlc_ros.tools.pretrain_cli import build_weights

pytestmark = [pytest.mark.ros, pytest.mark.slow]


@pytest.fixture(scope='module')
def runs(tmp_path_factory, ros_domain):
    """Run the experiment learning and frozen; return {(variant, learning): summary row}."""
    base = tmp_path_factory.mktemp('experiment')
    weights = str(base / 'pretrained.npz')
    build_weights(weights, log=lambda text: None)
    rows = {}
    cases = ((True, ['--laps', '3']), (False, ['--laps', '1', '--no-learning']))
    for learning, extra in cases:
        out = base / ('learning' if learning else 'frozen')
        rc = experiment.main(['--variant', 'both', '--weights', weights, '--out', str(out),
                              *extra])
        assert rc == 0, f'experiment failed (learning={learning}); logs under {out}'
        with open(os.path.join(out, 'summary.json')) as stream:
            for row in json.load(stream)['variants']:
                rows[(row['variant'], learning)] = row
    return rows


def _rms(row):
    return row['last_lap']['rms_norm']


def test_tracking_control_last_lap_rms_within_2mm(runs):
    row = runs[('tracking', True)]
    print(f'tracking: last-lap RMS |dx| {_rms(row) * 1e3:.3f} mm')
    assert row['laps'] == 3 and row['last_lap']['samples'] > 5000
    assert _rms(row) <= 2e-3


def test_region_control_stays_within_2b(runs):
    row = runs[('region', True)]
    frac = row['last_lap']['frac_within_2b']
    print(f'region: {frac:.1%} of the last lap within 2b')
    assert frac >= 0.95


def test_learning_beats_the_frozen_network(runs):
    ratios = {v: _rms(runs[(v, False)]) / _rms(runs[(v, True)]) for v in ('tracking', 'region')}
    for v, r in ratios.items():
        print(f'{v}: frozen {_rms(runs[(v, False)]) * 1e3:.3f} mm / learning '
              f'{_rms(runs[(v, True)]) * 1e3:.3f} mm = {r:.2f}x')
    assert ratios['tracking'] >= 3.0
    assert ratios['region'] > 1.0  # see the module docstring: ~2x measured, not 3x
    frozen = runs[('region', False)]['last_lap']['frac_within_2b']
    learned = runs[('region', True)]['last_lap']['frac_within_2b']
    print(f'region within 2b: frozen {frozen:.1%}, learning {learned:.1%}')
    assert learned >= 0.95 > frozen


@pytest.mark.parametrize('variant', ['tracking', 'region'])
def test_estimated_errors_of_every_module_decrease(runs, variant):
    est = runs[(variant, True)]['estimated_rms']
    assert set(est['last_lap']) == {'l1', 'l2'}
    for module, last in est['last_lap'].items():
        approach = est['approach'][module]
        print(f'{variant} {module}: approach {approach * 1e3:.3f} mm -> last lap '
              f'{last * 1e3:.3f} mm')
        assert last < approach


def test_runs_were_clean(runs):
    for (variant, learning), row in runs.items():
        assert row['controller_errors'] == [], (variant, learning)
        first = row['first_recorded_stamps']
        assert first['pose'] < experiment.START and first['tracking_error'] < experiment.START
        moves = experiment.START_MOVE + experiment.MOVE
        assert row['sim_seconds'] >= experiment.START + moves + 20.0 * (3 if learning else 1)
