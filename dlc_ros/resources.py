"""
Files the package ships (config/*.yaml), found where the running code lives.

Installed (colcon, ``ros2 run``): the data files are in ``share/dlc_ros``,
found through the ament index (``ament_index_python``).  Run from a source
checkout (``package.xml`` and ``config/`` next to the ``dlc_ros`` folder):
the checkout's own files, so code and configuration always come from the same
tree (an older install of dlc_ros on ``AMENT_PREFIX_PATH`` does not shadow
the files being edited).  Every lookup of a shipped file goes through here.
"""

import os

PACKAGE = 'dlc_ros'

#: the folder holding the dlc_ros and sim_bridge packages (a checkout or site-packages)
IMPORT_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


class ResourceError(FileNotFoundError):
    """A shipped file is not found; the message says where it was looked for."""


def checkout_root():
    """Return the source checkout this code runs from, or None when installed."""
    root = IMPORT_ROOT
    if (os.path.isfile(os.path.join(root, 'package.xml'))
            and os.path.isdir(os.path.join(root, 'config'))):
        return root
    return None


def share_directory():
    """Return share/dlc_ros of the installed package (or the checkout it runs from)."""
    root = checkout_root()
    if root is not None:
        return root
    try:
        from ament_index_python.packages import get_package_share_directory
        from ament_index_python.packages import PackageNotFoundError
    except ImportError as exc:
        raise ResourceError(f'{PACKAGE} is not run from a checkout and ament_index_python '
                            f'is not importable ({exc})') from exc
    try:
        return get_package_share_directory(PACKAGE)
    except (PackageNotFoundError, ValueError, OSError) as exc:  # OSError: no AMENT_PREFIX_PATH
        raise ResourceError(
            f'{PACKAGE} is not run from a checkout ({IMPORT_ROOT}) and not in the ament '
            f'index (AMENT_PREFIX_PATH={os.environ.get("AMENT_PREFIX_PATH", "")!r}): '
            'source the workspace (install/setup.sh)') from exc


def config_file(name):
    """Return the path of shipped ``config/<name>``; ResourceError if it is missing."""
    path = os.path.join(share_directory(), 'config', name)
    if not os.path.isfile(path):
        raise ResourceError(f'no shipped config file {name!r} (looked for {path})')
    return path


def read_params(path, node='dlc_controller'):
    """Return the ``ros__parameters`` of ``node`` in a ROS params YAML file (a dict)."""
    import yaml
    with open(path, encoding='utf-8') as stream:
        doc = yaml.safe_load(stream) or {}
    section = doc.get(node, doc.get('/' + node, {})) or {}
    return dict(section.get('ros__parameters', {}) or {})
