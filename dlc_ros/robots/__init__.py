"""
Robot descriptions: joint names and limits, kinematics and the MJCF model.

Read by the simulator and by the controller's tools; neither part of the
math core (which never knows which arm it drives) nor of the simulator.
:func:`get` returns the :class:`~dlc_ros.robots.description.RobotDescription`
of an arm by name (one of :data:`ROBOTS`).
"""

import importlib

#: Robot name -> module holding its DESCRIPTION.
_MODULES = {'ur5e': 'dlc_ros.robots.ur5e', 'panda': 'dlc_ros.robots.panda'}

#: Names accepted by :func:`get`; the first is the default arm.
ROBOTS = tuple(_MODULES)
DEFAULT_ROBOT = ROBOTS[0]


def get(name=DEFAULT_ROBOT):
    """Return the RobotDescription ``name``; raise ValueError naming the choices."""
    module = _MODULES.get(name)
    if module is None:
        raise ValueError(f'unknown robot {name!r}; choose one of {list(ROBOTS)}')
    return importlib.import_module(module).DESCRIPTION
