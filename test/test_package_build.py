"""
The package builds with colcon and every executable resolves like ros2 run.

``ros2cli`` is not installed in the wheel environment, so the test does what
``ros2 run dlc_ros <name>`` does: look the package prefix up in the ament index
(after sourcing the workspace) and execute ``<prefix>/lib/dlc_ros/<name>``.
"""

import os
import shutil
import subprocess
import sys

import pytest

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


def _in_workspace(ws, command):
    """Run ``command`` in bash after sourcing the workspace's setup.sh."""
    env = {k: v for k, v in os.environ.items() if k != 'PYTHONPATH'}
    script = f'. "{ws}/install/setup.sh" && {command}'
    return subprocess.run(['bash', '-c', script], cwd=ws, env=env,
                          capture_output=True, text=True, timeout=120)


def test_colcon_treats_it_as_an_ament_python_package(workspace):
    share = workspace / 'install' / 'dlc_ros' / 'share'
    assert (share / 'ament_index' / 'resource_index' / 'packages' / 'dlc_ros').is_file()
    assert (share / 'dlc_ros' / 'package.xml').is_file()
    # colcon-ros adds the ament prefix hook only to packages it recognises.
    assert (share / 'dlc_ros' / 'hook' / 'ament_prefix_path.dsv').is_file()
    assert sorted(p.name for p in (share / 'dlc_ros' / 'config').glob('*.yaml'))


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
