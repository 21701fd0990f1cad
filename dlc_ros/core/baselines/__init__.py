"""
Baseline controllers (issue 8), one module each, in the shared step pipeline.

Each module subclasses :class:`dlc_ros.core.pipeline.StepPipeline` and
registers itself (name, label, needs) in :mod:`dlc_ros.core.registry`,
which imports every module of this package: a new baseline is one new
module here.  ``registry.controllers()`` lists them with their summaries
(A0 known Jacobian, A1 frozen network, A2 adaptive Jacobian, A3 single
layer, A4 Broyden / RLS, A5 tracking-only network).
"""

from dlc_ros.core import registry


def baseline_names():
    """Return the registered controller names except the paper's own ``deep``."""
    return tuple(name for name in registry.names() if name != 'deep')


def make_baseline(name, config=None, num_joints=3, task_dim=3, **kwargs):
    """Return the registered controller ``name`` (ValueError naming the choices)."""
    return registry.make(name, config, num_joints, task_dim, **kwargs)
