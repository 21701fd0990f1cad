"""experiment's run folders: a new timestamped one per run, runs/latest a link, old runs kept."""

import datetime
import os

from dlc_ros.tools.run_dirs import new_run_dir

T0 = datetime.datetime(2026, 12, 15, 21, 30, 5, tzinfo=datetime.timezone.utc)


def test_each_run_gets_a_new_folder_and_latest_follows(tmp_path):
    base = tmp_path / 'runs'
    first = new_run_dir(str(base), T0)
    assert os.path.basename(first) == '20261215-213005'
    (base / 'latest' / 'pretrained.npz').write_bytes(b'weights')
    (base / 'latest' / 'summary.json').write_text('{}')
    second = new_run_dir(str(base), T0)  # same second: a suffix, nothing overwritten
    assert os.path.basename(second) == '20261215-213005-2'
    assert os.readlink(base / 'latest') == '20261215-213005-2'
    assert (base / '20261215-213005' / 'summary.json').is_file()  # the old run is kept
    # the previous weights are reused, not the results
    assert (base / 'latest' / 'pretrained.npz').read_bytes() == b'weights'
    assert not (base / 'latest' / 'summary.json').exists()


def test_an_old_real_latest_folder_is_kept_aside(tmp_path):
    base = tmp_path / 'runs'
    (base / 'latest').mkdir(parents=True)
    (base / 'latest' / 'summary.json').write_text('{}')
    path = new_run_dir(str(base), T0)
    assert os.path.islink(base / 'latest') and os.path.samefile(base / 'latest', path)
    assert (base / 'latest-20261215-213005' / 'summary.json').is_file()


def test_experiment_without_out_writes_a_new_run_folder(tmp_path, monkeypatch):
    from dlc_ros.tools import experiment
    monkeypatch.chdir(tmp_path)
    bad = tmp_path / 'bad.npz'
    bad.write_text('not weights')  # fails after the folder is made, before anything runs
    assert experiment.main(['--weights', str(bad), '--variant', 'tracking']) == 1
    assert experiment.main(['--weights', str(bad), '--variant', 'tracking']) == 1
    runs = sorted(p.name for p in (tmp_path / 'runs').iterdir())
    assert len(runs) == 3 and 'latest' in runs
    assert os.readlink(tmp_path / 'runs' / 'latest') == max(r for r in runs if r != 'latest')
