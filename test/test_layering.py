"""
The import graph of the package runs one way (README "Layout").

Units are the subpackages and top-level modules of ``dlc_ros`` and the
``sim_bridge`` package; every import (module level or inside a function) of
one unit by another must go to a strictly lower layer, so there is no cycle.
The math core imports neither rclpy, MuJoCo, the simulator nor a robot
description: nothing in it knows which arm it drives.
"""

import ast
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]

#: Layers, lowest first; a unit may import only units of lower layers.
LAYERS = (
    ('dlc_ros.contract', 'dlc_ros.robots', 'dlc_ros.resources', 'dlc_ros.cli',
     'dlc_ros.trajectory'),
    ('dlc_ros.core',),
    ('dlc_ros.experiment_config', 'dlc_ros.ros'),
    ('dlc_ros.recording',),
    ('dlc_ros.report', 'dlc_ros.nodes', 'sim_bridge'),
    ('dlc_ros.bench',),
    ('dlc_ros.tools',),
)
RANK = {unit: rank for rank, units in enumerate(LAYERS) for unit in units}
#: Third-party packages the core must not import.
NOT_IN_CORE = ('rclpy', 'mujoco', 'sim_bridge', 'dlc_ros.robots')


def unit_of(module):
    """Return the unit of a module name (None for third-party modules)."""
    parts = module.split('.')
    if parts[0] == 'sim_bridge':
        return 'sim_bridge'
    if parts[0] == 'dlc_ros':
        return 'dlc_ros' if len(parts) == 1 else f'dlc_ros.{parts[1]}'
    return None


def imports():
    """Yield (importing module path, unit, imported module) for every import."""
    for package in ('dlc_ros', 'sim_bridge'):
        for path in sorted((ROOT / package).rglob('*.py')):
            rel = path.relative_to(ROOT).with_suffix('')
            unit = unit_of('.'.join(rel.parts))
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                    names = ([f'dlc_ros.{a.name}' for a in node.names]
                             if node.module == 'dlc_ros' else [node.module])
                else:
                    continue
                for name in names:
                    yield str(rel), unit, name


def test_every_unit_has_a_layer():
    units = {unit for _, unit, _ in imports()} - {'dlc_ros'}
    missing = sorted(u for u in units if u not in RANK)
    assert not missing, f'units without a layer in LAYERS: {missing}'


def test_imports_run_down_the_layers_only():
    bad = []
    for path, unit, name in imports():
        target = unit_of(name)
        if target is None or target == unit or target == 'dlc_ros' or unit == 'dlc_ros':
            continue
        if RANK[target] >= RANK[unit]:
            bad.append(f'{path}: {unit} (layer {RANK[unit]}) imports {name} '
                       f'(layer {RANK[target]})')
    assert not bad, 'imports against the layering:\n' + '\n'.join(bad)


def test_core_knows_no_ros_no_simulator_and_no_arm():
    bad = [f'{path}: {name}' for path, unit, name in imports()
           if unit == 'dlc_ros.core' and any(name == n or name.startswith(n + '.')
                                             for n in NOT_IN_CORE)]
    assert not bad, 'dlc_ros/core imports:\n' + '\n'.join(bad)
    words = ('ur5e', 'panda', 'UR5e')
    named = [f'{p.relative_to(ROOT)}: {w}' for p in sorted((ROOT / 'dlc_ros/core').rglob('*.py'))
             for w in words if w in p.read_text()]
    assert not named, 'dlc_ros/core names an arm:\n' + '\n'.join(named)
