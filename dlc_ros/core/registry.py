"""
Registry of the controllers the package can host (``controller_type``).

Every controller registers itself in its own module with :func:`register`:
its name, a one-line summary, its benchmark label and what it **needs** from
the host (the controller node, the benchmark) besides the config and the
sizes:

- :data:`TRUE_JACOBIAN`: ``jacobian_fn(q) -> (p, m)``, the ground truth
  (evaluation only; the node feeds it from ``/sim/jacobian``);
- :data:`KINEMATIC_STRUCTURE`: ``dh_table`` (the arm's DH table) and
  ``fixed_angles`` (the joints not controlled, held there), the controlled
  joints being the arm's leading ones;
- :data:`INITIAL_JACOBIAN`: ``initial_jacobian`` (p, m); a host without a
  better one passes zeros and calls ``start_from_jacobian`` before the first
  step;
- :data:`POSE_NOISE`: ``measurement_noise`` (m), the pose sensor's noise
  standard deviation per axis as the user states it (0: exact sensing).

What a controller **can** do (weights files, learning, re-initialisation)
is its ``capabilities`` (dlc_ros.core.pipeline), asked of the instance.

:func:`discover` imports every module of :mod:`dlc_ros.core.baselines` (and
the deep controller), so adding a controller is one new module there and
nothing else.  A module elsewhere (a test, a user package) registers by
being imported.
"""

import dataclasses
import importlib
import pkgutil

TRUE_JACOBIAN = 'true_jacobian'
KINEMATIC_STRUCTURE = 'kinematic_structure'
INITIAL_JACOBIAN = 'initial_jacobian'
POSE_NOISE = 'pose_noise'
NEEDS = (TRUE_JACOBIAN, KINEMATIC_STRUCTURE, INITIAL_JACOBIAN, POSE_NOISE)


@dataclasses.dataclass(frozen=True)
class ControllerInfo:
    """
    One registered controller.

    ``factory(config, num_joints, task_dim, **kwargs)`` returns the
    controller; ``order`` sorts :func:`names` (table and choice order).
    """

    name: str
    factory: object
    summary: str
    label: str
    needs: frozenset
    order: int


_REGISTRY = {}
_discovered = False


def register(name, summary, *, label=None, needs=(), order=100):
    """
    Return a decorator that registers ``factory`` (a class or function) as ``name``.

    ``needs``: a subset of :data:`NEEDS`.  Registering a name twice with
    another factory raises ValueError (two modules claiming one name).
    """
    unknown = set(needs) - set(NEEDS)
    if unknown:
        raise ValueError(f'controller {name!r}: unknown needs {sorted(unknown)}; '
                         f'choose from {list(NEEDS)}')

    def decorator(factory):
        info = ControllerInfo(name, factory, summary, label or name, frozenset(needs), order)
        old = _REGISTRY.get(name)
        if old is not None and old.factory is not factory \
                and _qualname(old.factory) != _qualname(factory):
            raise ValueError(f'controller {name!r} is registered twice '
                             f'({_qualname(old.factory)}, {_qualname(factory)})')
        _REGISTRY[name] = info
        return factory
    return decorator


def _qualname(obj):
    return f'{getattr(obj, "__module__", "?")}.{getattr(obj, "__qualname__", repr(obj))}'


def discover():
    """Import the deep controller and every module of dlc_ros.core.baselines (once)."""
    global _discovered
    if _discovered:
        return
    _discovered = True
    importlib.import_module('dlc_ros.core.controller')
    package = importlib.import_module('dlc_ros.core.baselines')
    for mod in pkgutil.iter_modules(package.__path__):
        importlib.import_module(f'{package.__name__}.{mod.name}')


def controllers():
    """Return every ControllerInfo, in table order."""
    discover()
    return sorted(_REGISTRY.values(), key=lambda i: (i.order, i.name))


def names():
    """Return the registered controller names, in table order."""
    return tuple(info.name for info in controllers())


def info(name):
    """Return the ControllerInfo of ``name``; ValueError naming the choices otherwise."""
    discover()
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ValueError(f'unknown controller {name!r}; choose one of {list(names())}') \
            from None


def make(name, config=None, num_joints=3, task_dim=3, **kwargs):
    """Build controller ``name``; keyword arguments go to its factory (needs, gains)."""
    return info(name).factory(config, num_joints, task_dim, **kwargs)
