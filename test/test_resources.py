"""Shipped files are found where the running code lives (dlc_ros.resources)."""

import os
import re
import shutil
import subprocess
import sys

import pytest

from dlc_ros import resources

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_a_checkout_reads_its_own_config():
    assert resources.checkout_root() == REPO
    assert resources.config_file('sim.yaml') == os.path.join(REPO, 'config', 'sim.yaml')
    with pytest.raises(resources.ResourceError, match='no_such.yaml'):
        resources.config_file('no_such.yaml')


def test_read_params_takes_the_node_section(tmp_path):
    path = tmp_path / 'p.yaml'
    path.write_text('/dlc_controller:\n  ros__parameters:\n    eta: 0.5\nsim:\n  x: 1\n')
    assert resources.read_params(str(path)) == {'eta': 0.5}
    assert resources.read_params(str(path), 'other') == {}


def _installed_copy(tmp_path):
    """Copy the packages into a site folder with no checkout around them."""
    site = tmp_path / 'site'
    site.mkdir()
    for pkg in ('dlc_ros', 'sim_bridge'):
        shutil.copytree(os.path.join(REPO, pkg), site / pkg,
                        ignore=shutil.ignore_patterns('__pycache__'))
    return site


def _lookup(site, prefix):
    env = {k: v for k, v in os.environ.items() if k not in ('PYTHONPATH', 'AMENT_PREFIX_PATH')}
    env['PYTHONPATH'] = str(site)
    if prefix:
        env['AMENT_PREFIX_PATH'] = str(prefix)
    code = ('from dlc_ros.resources import config_file, ResourceError\n'
            'try:\n    print(config_file("sim.yaml"))\n'
            'except ResourceError as exc:\n    print("ERR", exc)\n')
    out = subprocess.run([sys.executable, '-c', code], env=env, cwd=str(site.parent),
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


def test_installed_code_reads_share_through_the_ament_index(tmp_path):
    site = _installed_copy(tmp_path)
    prefix = tmp_path / 'prefix'
    (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages').mkdir(parents=True)
    (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' / 'dlc_ros').touch()
    (prefix / 'share' / 'dlc_ros' / 'config').mkdir(parents=True)
    (prefix / 'share' / 'dlc_ros' / 'config' / 'sim.yaml').write_text('sim: {}\n')
    assert _lookup(site, prefix) == str(prefix / 'share' / 'dlc_ros' / 'config' / 'sim.yaml')
    missing = _lookup(site, None)
    assert missing.startswith('ERR') and 'ament index' in missing and 'setup.sh' in missing


def test_no_other_module_finds_files_through_the_source_tree():
    # every shipped-file lookup goes through dlc_ros.resources
    pattern = re.compile(r'__file__|REPO_ROOT|[\'"]config[\'"]\s*,')
    offenders = []
    for pkg in ('dlc_ros', 'sim_bridge'):
        for folder, _, files in os.walk(os.path.join(REPO, pkg)):
            for name in files:
                path = os.path.join(folder, name)
                if not name.endswith('.py') or path.endswith(os.path.join('dlc_ros',
                                                                          'resources.py')):
                    continue
                with open(path, encoding='utf-8') as stream:
                    for number, line in enumerate(stream, 1):
                        if pattern.search(line):
                            offenders.append(f'{os.path.relpath(path, REPO)}:{number}: '
                                             f'{line.strip()}')
    assert not offenders, '\n'.join(offenders)
