"""The ``report`` executable on synthetic runs: metrics from the messages, figures, errors."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from report_support import write_run

from dlc_ros.report.cli import main


def _direct(dx, mask, b):
    d = dx[mask]
    worst = np.abs(d).max(axis=1)
    return (np.sqrt(np.mean(np.sum(d ** 2, axis=1))), np.linalg.norm(d, axis=1).max(),
            np.mean(worst <= b), np.mean(worst <= 2 * b))


@pytest.mark.parametrize('plain_recorder', [False, True])
def test_report_metrics_equal_direct_computation(tmp_path, capsys, plain_recorder):
    # plain_recorder: wall-clock log times; learning_state_stamped times the flags by stamp
    meta = {'lap_start': '100.5', 'lap_period': '1.5', 'laps': '2', 'variant': 'region',
            'bound': '0.0012'}
    data = write_run(tmp_path / 'run.mcap', n=400, metadata=meta,
                     plain_recorder=plain_recorder)
    assert main([str(tmp_path / 'run.mcap'), '--out', str(tmp_path / 'out')]) == 0
    report = json.loads((tmp_path / 'out' / 'metrics.json').read_text())
    assert report['complete'] and report['modules'] == [1, 2]
    assert report['bound'] == 0.0012 and report['variant'] == 'region'
    assert len(report['laps']) == 2
    t = data['t']
    for k, lap in enumerate(report['laps']):
        mask = (t >= 100.5 + 1.5 * k) & (t < 100.5 + 1.5 * (k + 1))
        rms, mx, in_b, in_2b = _direct(data['dx'], mask, 0.0012)
        tr = lap['tracking']
        assert tr['samples'] == mask.sum()
        assert tr['rms_norm'] == pytest.approx(rms) and tr['max_norm'] == pytest.approx(mx)
        assert tr['frac_within_b'] == pytest.approx(in_b)
        assert tr['frac_within_2b'] == pytest.approx(in_2b)
        assert tr['rms_axis'] == pytest.approx(np.sqrt(np.mean(data['dx'][mask] ** 2, axis=0)))
        e2 = data['est'][2][mask]
        assert lap['estimated']['l2']['rms_norm'] == pytest.approx(
            np.sqrt(np.mean(np.sum(e2 ** 2, axis=1))))
        assert lap['saturation'] == {'damped': int(data['damped'][mask].sum()),
                                     'velocity_scaled': int(data['velocity_scaled'][mask].sum())}
        d = np.diff(data['cmd'][mask], axis=0)          # command change per step
        cmd = lap['command']
        assert cmd['samples'] == mask.sum()
        assert cmd['rms_change'] == pytest.approx(np.sqrt(np.mean(np.sum(d ** 2, axis=1))))
        assert cmd['max_change'] == pytest.approx(np.linalg.norm(d, axis=1).max())
        # lap 1 is before the relay starts (step 200 = t 102 s), lap 2 after it
        assert (cmd['max_change'] < 0.01) == (k == 0)
    for name in ('estimated_error_l1.png', 'estimated_error_l2.png', 'tracking_error.png',
                 'trajectory_3d.png', 'results.png', 'lap_errors.png'):
        assert (tmp_path / 'out' / name).read_bytes()[:4] == b'\x89PNG'
    err = capsys.readouterr().err
    assert '100 %' in err


def test_cli_overrides_metadata_and_whole_run_is_one_lap(tmp_path):
    data = write_run(tmp_path / 'run.mcap', n=120, modules=3, metadata={'lap_period': '0.3'})
    out = tmp_path / 'out'
    assert main([str(tmp_path / 'run.mcap'), '--out', str(out), '--lap-period', '1000',
                 '--no-figures', '--quiet']) == 0
    report = json.loads((out / 'metrics.json').read_text())
    assert report['modules'] == [1, 2, 3] and len(report['laps']) == 1
    assert report['laps'][0]['tracking']['samples'] == len(data['t'])
    assert not [p for p in os.listdir(out) if p.endswith('.png')]


def test_truncated_run_is_reported_up_to_last_chunk(tmp_path):
    path = tmp_path / 'run.mcap'
    write_run(path, n=300)
    blob = path.read_bytes()
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(blob[:int(len(blob) * 0.5)])
    assert main([str(cut), '--out', str(tmp_path / 'out'), '--no-figures', '--quiet']) == 0
    report = json.loads((tmp_path / 'out' / 'metrics.json').read_text())
    assert not report['complete'] and report['truncated_reason']
    assert 0 < report['overall']['tracking']['samples'] < 300


def test_not_mcap_is_a_clear_error(tmp_path):
    bad = tmp_path / 'notes.mcap'
    bad.write_text('this is not a recording\n')
    proc = subprocess.run([sys.executable, '-m', 'dlc_ros.report.cli', str(bad), '--out',
                           str(tmp_path / 'out')], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1
    assert 'not an MCAP file' in proc.stderr and 'Traceback' not in proc.stderr
