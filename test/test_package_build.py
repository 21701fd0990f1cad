"""
The package builds with colcon, every executable resolves like ros2 run, and the install works.

``ros2cli`` is not installed in the wheel environment, so the test does what
``ros2 run dlc_ros <name>`` does: look the package prefix up in the ament index
(after sourcing the workspace) and execute ``<prefix>/lib/dlc_ros/<name>``.
The installed ``experiment`` (one short lap) and ``sim`` + ``recorder`` run
from the install prefix only: no source tree on PYTHONPATH, the working
directory outside the checkout, config from share/dlc_ros.
"""

import os
import shutil
import signal
import subprocess
import sys
import time

import pytest

from dlc_ros.recording.reader import read_recording

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXECUTABLES = ['sim', 'controller', 'trajectory', 'recorder', 'replay',
               'report', 'pretrain', 'experiment', 'benchmark']


@pytest.fixture(scope='module')
def workspace(tmp_path_factory):
    if shutil.which('colcon') is None:
        pytest.skip('colcon is not installed')
    ws = tmp_path_factory.mktemp('ws')
    (ws / 'src').mkdir()
    os.symlink(REPO, ws / 'src' / 'dlc_ros')
    result = subprocess.run(
        ['colcon', 'build', '--base-paths', 'src', '--build-base', 'build',
         '--install-base', 'install'],
        cwd=ws, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    return ws


def _in_workspace(ws, command, timeout=120, popen=False, log=None):
    """Run ``command`` in bash after sourcing the workspace's setup.sh (no PYTHONPATH)."""
    env = {k: v for k, v in os.environ.items() if k != 'PYTHONPATH'}
    script = f'. "{ws}/install/setup.sh" && {command}'
    if popen:
        return subprocess.Popen(['bash', '-c', f'{script}'], cwd=ws, env=env, stdout=log,
                                stderr=subprocess.STDOUT, start_new_session=True)
    return subprocess.run(['bash', '-c', script], cwd=ws, env=env,
                          capture_output=True, text=True, timeout=timeout)


def _exe(ws, name):
    return ws / 'install' / 'dlc_ros' / 'lib' / 'dlc_ros' / name


def test_colcon_treats_it_as_an_ament_python_package(workspace):
    share = workspace / 'install' / 'dlc_ros' / 'share'
    assert (share / 'ament_index' / 'resource_index' / 'packages' / 'dlc_ros').is_file()
    assert (share / 'dlc_ros' / 'package.xml').is_file()
    # colcon-ros adds the ament prefix hook only to packages it recognises.
    assert (share / 'dlc_ros' / 'hook' / 'ament_prefix_path.dsv').is_file()
    assert sorted(p.name for p in (share / 'dlc_ros' / 'config').glob('*.yaml'))
    # the interface contract and the Foxglove layout travel with the package
    assert (share / 'dlc_ros' / 'docs' / 'interface.md').is_file()
    assert (share / 'dlc_ros' / 'docs' / 'foxglove_layout.json').is_file()


def test_every_executable_resolves_and_starts(workspace):
    lookup = (f'{sys.executable} -c "from ament_index_python.packages import '
              'get_package_prefix; print(get_package_prefix(\'dlc_ros\'))"')
    result = _in_workspace(workspace, lookup)
    assert result.returncode == 0, result.stderr
    prefix = result.stdout.strip().splitlines()[-1]
    assert os.path.realpath(prefix) == os.path.realpath(workspace / 'install' / 'dlc_ros')
    for name in EXECUTABLES:
        exe = os.path.join(prefix, 'lib', 'dlc_ros', name)
        assert os.access(exe, os.X_OK), f'{exe} is not executable'
        started = _in_workspace(workspace, f'"{exe}" --help')
        assert started.returncode == 0, f'{name} --help: {started.stderr}'
        assert 'usage' in started.stdout.lower(), f'{name} printed no usage'


def test_installed_code_and_config_come_from_the_install(workspace):
    probe = (f'{sys.executable} -c "import dlc_ros, sim_bridge; from dlc_ros import resources; '
             'print(dlc_ros.__file__); print(sim_bridge.__file__); '
             'print(resources.checkout_root()); print(resources.config_file(\'sim.yaml\'))"')
    result = _in_workspace(workspace, probe)
    assert result.returncode == 0, result.stderr
    pkg, bridge, checkout, sim_yaml = result.stdout.strip().splitlines()[-4:]
    install = str(workspace / 'install' / 'dlc_ros')
    assert pkg.startswith(install) and bridge.startswith(install)
    assert checkout == 'None'
    assert sim_yaml == os.path.join(install, 'share', 'dlc_ros', 'config', 'sim.yaml')


@pytest.fixture(scope='module')
def installed_run(workspace, tmp_path_factory):
    """Run the installed ``experiment``: tracking, one lap of T = 4 s, small weights."""
    from dlc_ros.tools.pretrain_cli import build_weights
    out = tmp_path_factory.mktemp('installed_run')
    weights = out / 'weights.npz'
    build_weights(str(weights), samples=1000, epochs=100, log=lambda text: None)
    result = _in_workspace(workspace, f'cd "{out}" && "{_exe(workspace, "experiment")}" '
                           f'--variant tracking --laps 1 --period 4 --weights "{weights}" '
                           f'--out "{out}/run"', timeout=600)
    return out / 'run', result


@pytest.mark.slow
@pytest.mark.ros
def test_installed_experiment_runs_one_lap(workspace, installed_run):
    run, result = installed_run
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert (run / 'summary.json').is_file() and (run / 'tracking' / 'metrics.json').is_file()
    share = str(workspace / 'install' / 'dlc_ros' / 'share' / 'dlc_ros' / 'config')
    first = (run / 'tracking' / 'logs' / 'controller.log').read_text().splitlines()[0]
    assert f'{share}/tracking.yaml' in first and f'{share}/experiment_tracking.yaml' in first
    recording = read_recording(run / 'tracking' / 'run.mcap')
    assert recording.complete and recording.counts()['/dlc_controller/tracking_error'] > 1000


@pytest.mark.slow
@pytest.mark.ros
def test_experiment_recording_holds_markers_decodable_with_rosbags(installed_run):
    from rosbags.typesys import get_typestore, Stores
    from rosbags.typesys.msg import get_types_from_msg
    run, result = installed_run
    assert result.returncode == 0, result.stderr[-3000:]
    recording = read_recording(run / 'tracking' / 'run.mcap')
    store = get_typestore(Stores.EMPTY)
    for channel in recording.channels.values():
        schema = recording.schemas[channel.schema_id]
        store.register(get_types_from_msg(schema.data.decode(), schema.name))
    seen = {}
    for raw in recording.messages:
        if raw.topic in ('/sim/markers', '/dlc_controller/markers'):
            msg = store.deserialize_cdr(raw.data, 'visualization_msgs/msg/MarkerArray')
            for marker in msg.markers:
                assert marker.header.frame_id == 'base'
                seen.setdefault(raw.topic, set()).add(marker.ns)
    assert seen['/sim/markers'] == {'arm', 'joints', 'tool', 'trail', 'jacobian_true'}
    assert seen['/dlc_controller/markers'] == {'desired_path', 'desired', 'jacobian_learned'}
    counts = recording.counts()
    sim_seconds = float(recording.metadata_dict('dlc_ros')['trajectory_start']) + 15.0 + 4.0
    assert counts['/sim/markers'] >= 25 * sim_seconds  # ~30 Hz of simulated time
    # one stamped learning state per step, like the tracking error (reliable, depth 10:
    # a loaded machine may lose a few at the recorder)
    steps = counts['/dlc_controller/tracking_error']
    assert abs(counts['/dlc_controller/learning_state_stamped'] - steps) <= 0.01 * steps


@pytest.mark.slow
@pytest.mark.ros
def test_installed_sim_and_recorder(workspace, tmp_path):
    mcap = tmp_path / 'sim.mcap'
    sim_log, rec_log = open(tmp_path / 'sim.log', 'w'), open(tmp_path / 'rec.log', 'w')
    rec = _in_workspace(workspace, f'exec "{_exe(workspace, "recorder")}" --output "{mcap}" '
                        '--topics /joint_states /sim/markers --flush-period 0.2',
                        popen=True, log=rec_log)
    sim = _in_workspace(workspace, f'exec "{_exe(workspace, "sim")}" --ros-args -p '
                        'mode:=realtime', popen=True, log=sim_log)
    try:
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline:
            try:
                counts = read_recording(mcap).counts()
            except Exception:  # noqa: BLE001 - not created yet
                counts = {}
            if counts.get('/sim/markers', 0) >= 20 and counts.get('/joint_states', 0) >= 100:
                break
            time.sleep(0.5)
    finally:
        for proc in (sim, rec):
            proc.send_signal(signal.SIGINT)
        codes = [proc.wait(timeout=30) for proc in (sim, rec)]
        sim_log.close()
        rec_log.close()
    assert codes == [0, 0], (tmp_path / 'rec.log').read_text()[-2000:]
    recording = read_recording(mcap)
    assert recording.complete
    assert recording.counts()['/sim/markers'] >= 20, (tmp_path / 'rec.log').read_text()
