"""
scripts/setup_env.sh: idempotent when sourced twice, offline once prepared, executables on PATH.

A throwaway root (the real setup_env.sh, setup.py, setup.cfg, package.xml,
the packages linked, empty requirement files) and a throwaway venv that sees
this environment's site-packages through a ``.pth`` file, so nothing is
downloaded and the shared venv is never touched.  That venv imports rclpy
(the situation of ROS wheels in a venv), which used to flip the script's
"system ROS" detection on the second source and re-run pip.
"""

import os
import shutil
import subprocess
import sys
import sysconfig

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope='module')
def root(tmp_path_factory):
    base = tmp_path_factory.mktemp('setup_env')
    root = base / 'root'
    (root / 'scripts').mkdir(parents=True)
    shutil.copy(os.path.join(REPO, 'scripts', 'setup_env.sh'), root / 'scripts')
    for name in ('setup.py', 'setup.cfg', 'package.xml'):
        shutil.copy(os.path.join(REPO, name), root / name)
    for name in ('dlc_ros', 'sim_bridge', 'resource', 'config'):
        os.symlink(os.path.join(REPO, name), root / name)
    (root / 'requirements').mkdir()
    for name in ('python.txt', 'dev.txt', 'ros-wheels.txt'):
        (root / 'requirements' / name).write_text('# empty: nothing to download\n')
    venv = base / 'venv'
    # `python3` on PATH (the script's default): the base interpreter, without rclpy
    bindir = base / 'bin'
    bindir.mkdir()
    python = bindir / 'python3'
    os.symlink(os.path.join(sys.base_prefix, 'bin', 'python3'), python)
    subprocess.run([str(python), '-m', 'venv', str(venv)], check=True, timeout=120)
    site = subprocess.run([str(venv / 'bin' / 'python'), '-c',
                           'import sysconfig; print(sysconfig.get_path("purelib"))'],
                          capture_output=True, text=True, check=True).stdout.strip()
    with open(os.path.join(site, 'outer.pth'), 'w') as stream:
        stream.write(sysconfig.get_path('purelib') + '\n')
    return root, venv, python


def _source(root, venv, python, script, extra_env=None):
    env = {k: v for k, v in os.environ.items()
           if k not in ('VIRTUAL_ENV', 'PYTHONPATH', 'AMENT_PREFIX_PATH')}
    env['PATH'] = os.pathsep.join(p for p in env['PATH'].split(os.pathsep)
                                  if not p.startswith(sys.prefix))
    env['PATH'] = os.path.dirname(python) + os.pathsep + env['PATH']
    env.pop('DLC_PYTHON', None)
    env.update(DLC_VENV=str(venv), **(extra_env or {}))
    return subprocess.run(['bash', '-c', f'set -eu\nsource "{root}/scripts/setup_env.sh"\n'
                           + script], cwd=str(root), env=env, capture_output=True, text=True,
                          timeout=300)


def test_sourced_twice_installs_once_and_the_second_is_offline(root):
    root, venv, python = root
    offline = {'PIP_NO_INDEX': '1', 'PIP_FIND_LINKS': '', 'PIP_INDEX_URL': 'http://127.0.0.1:9/'}
    script = ('cat "$DLC_VENV/.dlc_requirements.sha256"\n'
              'echo ---- >&2\n'
              'source scripts/setup_env.sh\n'
              'cat "$DLC_VENV/.dlc_requirements.sha256"\n'
              'python -c "import rclpy"\n')
    first = _source(root, venv, python, script, offline)
    assert first.returncode == 0, first.stderr
    before, after = first.stderr.split('----')
    assert 'installing' in before  # the first source prepares the venv
    assert 'installing' not in after and 'failed' not in after, after
    stamps = first.stdout.split()
    assert len(stamps) == 2 and stamps[0] == stamps[1] and stamps[0].endswith('-0')
    again = _source(root, venv, python, 'true', offline)
    assert again.returncode == 0 and 'installing' not in again.stderr, again.stderr


def test_executables_are_on_path_and_start(root):
    root, venv, python = root
    done = _source(root, venv, python, 'for e in sim controller trajectory recorder replay '
                   'report pretrain experiment benchmark; do command -v "$e"; done\n'
                   'controller --help\nexperiment --help\n'
                   'echo "PATH=$PATH"; echo "PYTHONPATH=$PYTHONPATH"\n'
                   'source scripts/setup_env.sh\necho "PATH=$PATH"; echo "PYTHONPATH=$PYTHONPATH"')
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    found = [ln for ln in lines[:9]]
    assert all(path.startswith(str(venv)) for path in found), found
    assert 'usage: experiment' in done.stdout
    paths = [ln for ln in lines if ln.startswith(('PATH=', 'PYTHONPATH='))]
    # a second source adds nothing twice
    assert paths[0] == paths[2] and paths[1] == paths[3]
