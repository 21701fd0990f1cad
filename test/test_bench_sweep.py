"""A tiny `benchmark sweep`: every output is written and agrees with the runs (no timing)."""

import json
import os

import pytest

from dlc_ros.bench import sweep
from dlc_ros.tools import benchmark

pytestmark = pytest.mark.slow


def test_tiny_sweep_writes_consistent_outputs(tmp_path, capsys):
    out = tmp_path / 'sweep'
    rc = benchmark.main(['sweep', '--quick', '--laps', '2', '--controllers', 'deep_tracking',
                         'A5_tracking_only', '--trajectories', 'circle', '--alphas', '16', '64',
                         '--betas', '0.01', '--sweep-seeds', '0', '--workers', '2',
                         '--out', str(out)])
    assert rc == 0
    text = capsys.readouterr().out
    for name in ('sweep.json', 'sweep.md', 'sweep_heatmap.png', 'sweep_laps.png',
                 'sweep_rows.jsonl'):
        assert os.path.getsize(out / name) > 0, name
    data = json.loads((out / 'sweep.json').read_text())
    rows = data['rows']
    assert len(rows) == 4                         # 2 controllers x 2 alphas x 1 beta x 1 seed
    assert {(r['controller'], r['alpha']) for r in rows} == {
        (c, a) for c in ('deep_tracking', 'A5_tracking_only') for a in (16.0, 64.0)}
    for r in rows:
        assert len(r['lap_rms_mm']) == 2 and r['laps'] == 2
        assert r['beta'] == 0.01 and r['trajectory'] == 'circle'
        if r['last_lap_rms_mm'] is not None:       # the per-lap list ends with the last lap
            assert r['lap_rms_mm'][-1] == pytest.approx(r['last_lap_rms_mm'], rel=1e-9)
    assert len((out / 'sweep_rows.jsonl').read_text().splitlines()) == 4
    agg = {(a['controller'], a['alpha']): a for a in data['aggregate']}
    for r in rows:
        a = agg[(r['controller'], r['alpha'])]
        assert a['seeds'] == 1
        if not a['bad']:
            assert a['last_rms_mean'] == pytest.approx(r['last_lap_rms_mm'])
    # the rule's choice is the cell with the smallest worst case among the cells that ran clean
    for ctrl, (alpha, beta) in data['chosen'].items():
        clean = [r for r in rows if r['controller'] == ctrl and not r['diverged']
                 and not r['error_steps']]
        best = min(clean, key=lambda r: r['last_lap_rms_mm'])
        assert (best['alpha'], best['beta']) == (alpha, beta)
    assert 'Gain rule' in text and 'deep_tracking' in (out / 'sweep.md').read_text()


def test_gain_rule_prefers_good_everywhere_over_best_on_one():
    rows = []
    for (a, kind, rms) in [(1.0, 'lemniscate', 0.1), (1.0, 'circle', 5.0),
                           (2.0, 'lemniscate', 0.5), (2.0, 'circle', 0.6)]:
        rows.append(dict(prior_name='default', controller='deep_tracking', trajectory=kind,
                         alpha=a, beta=0.01, diverged=False, error_steps=0,
                         last_lap_rms_mm=rms, last_lap_max_mm=2 * rms, lap_rms_mm=[3.0, rms],
                         reach_1mm_s=None, first_error=''))
    best, ranking = sweep.choose(sweep.aggregate(rows), 'deep_tracking')
    assert best == (2.0, 0.01) and ranking[0][2] == pytest.approx(0.6)


def test_gain_rule_needs_every_sensing_condition():
    """A cell best under ideal sensing but failing under camera sensing is not chosen."""
    rows = []
    for (a, cond, rms, bad) in [(1.0, 'ideal', 0.1, False), (1.0, 'camera', None, True),
                                (2.0, 'ideal', 0.3, False), (2.0, 'camera', 0.6, False)]:
        rows.append(dict(prior_name='default', controller='deep_tracking',
                         trajectory='lemniscate', condition=cond, alpha=a, beta=0.01,
                         diverged=bad, error_steps=0, last_lap_rms_mm=rms,
                         last_lap_max_mm=rms and 2 * rms, lap_rms_mm=[3.0, rms],
                         reach_1mm_s=None, first_error=''))
    agg = sweep.aggregate(rows)
    assert sweep.trajectories_of(agg) == ['lemniscate', 'lemniscate camera']
    best, ranking = sweep.choose(agg, 'deep_tracking')
    assert best == (2.0, 0.01) and ranking[0][2] == pytest.approx(0.6)
    assert [len(j) for j in sweep.jobs(['deep_tracking'], ['circle'], [1.0], [0.1], [0],
                                       sensing=('ideal', 'camera'))] == [10, 10]
    with pytest.raises(ValueError):
        sweep.jobs(sensing=('fog',))
