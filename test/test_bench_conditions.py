"""The benchmark's condition grid: job order, seed-free copies, checkpoint resume, table."""

import numpy as np

from dlc_ros.bench import condition_grid as grid


def _fake(args):
    name, kind, cond, seed = args[:4]
    rms = 1.0 + seed if name == 'deep_tracking' else 0.5
    return dict(controller=name, trajectory=kind, condition=cond, seed=seed,
                last_lap_rms_mm=rms, last_lap_max_mm=2 * rms, diverged=False, error_steps=0,
                first_error='', wall_s=0.0)


def test_grid_copies_seed_free_runs_and_resumes(monkeypatch, tmp_path):
    """A4 under exact sensing runs once per trajectory; a checkpoint skips finished runs."""
    calls = []

    def job(args):
        calls.append(args[:4])
        return _fake(args)

    monkeypatch.setattr(grid, '_job', job)
    monkeypatch.setattr(grid, 'pretrained_weights', lambda *a, **k: None)
    monkeypatch.setattr(grid.concurrent.futures, 'ProcessPoolExecutor',
                        grid.concurrent.futures.ThreadPoolExecutor)
    ckpt = tmp_path / 'runs.jsonl'
    args = (['deep_tracking', 'A4_broyden'], ['circle'], ['ideal', 'camera'], range(3))
    rows = grid.run(*args, log=lambda *_: None, checkpoint=str(ckpt))
    assert len(rows) == 12
    assert sorted(c for c in calls if c[0] == 'A4_broyden') == [
        ('A4_broyden', 'circle', 'camera', s) for s in range(3)] + [
        ('A4_broyden', 'circle', 'ideal', 0)]
    copied = [r for r in rows if r.get('copied_from_seed') == 0]
    assert {(r['condition'], r['seed']) for r in copied} == {('ideal', 1), ('ideal', 2)}
    assert len(ckpt.read_text().splitlines()) == 10
    calls.clear()
    again = grid.run(*args, log=lambda *_: None, checkpoint=str(ckpt))
    assert calls == [] and len(again) == 12
    agg = grid.aggregate(again)
    s = agg[('circle', 'camera', 'deep_tracking')]
    assert s['rms_mean'] == np.mean([1.0, 2.0, 3.0]) and (s['rms_min'], s['rms_max']) == (1, 3)
    text = grid.tables(agg, ['deep_tracking', 'A4_broyden'], ['circle'], ['ideal', 'camera'])
    assert '| deep_tracking' in text and '2 [1-3]' in text
    compact = grid.compact_table(agg, ['deep_tracking'], ['circle'], ['ideal', 'camera'])
    assert 'camera (circ)' in compact and compact.rstrip().endswith('2 |')


def test_grid_runs_every_job_on_the_requested_k_p_clock(monkeypatch):
    """The benchmark's --kp-ramp-start reaches every run of the grid (ignored before)."""
    clocks = []

    def job(args):
        clocks.append(args[-1])
        return _fake(args)

    monkeypatch.setattr(grid, '_job', job)
    monkeypatch.setattr(grid, 'pretrained_weights', lambda *a, **k: None)
    monkeypatch.setattr(grid.concurrent.futures, 'ProcessPoolExecutor',
                        grid.concurrent.futures.ThreadPoolExecutor)
    for clock in ('plan', 'lemniscate'):
        clocks.clear()
        grid.run(['deep_region'], ['circle'], ['camera'], range(2), log=lambda *_: None,
                 kp_ramp_start=clock)
        assert clocks == [clock, clock]
