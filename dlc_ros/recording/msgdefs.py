"""
Message definitions and classes from a ROS 2 type name.

``ros2 bag record`` stores, for each topic type, the full ``ros2msg`` text in
the MCAP schema: the type's own ``.msg`` file followed by every message type it
depends on (recursively, each once, dependencies in sorted order), each
preceded by a line of 80 ``=`` and ``MSG: <type as written in the .msg>``.
The files come from the installed packages (``share/<pkg>/msg/<Name>.msg``,
found through the ament index, or else next to the imported Python message
package: ``<prefix>/lib/pythonX.Y/site-packages/<pkg>`` -> ``<prefix>/share/<pkg>``,
for ROS wheels in a venv whose prefix is not on ``AMENT_PREFIX_PATH``), so
readers (Foxglove, rosbags, mcap-ros2) decode the file without the packages.
"""

import importlib
import os
import re
import struct

from ament_index_python.packages import get_package_share_directory
from ament_index_python.packages import PackageNotFoundError

SEPARATOR = '=' * 80
PRIMITIVES = frozenset((
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16',
    'uint16', 'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'))
_NAME = r'[A-Za-z][A-Za-z0-9_]*'
_TYPE_RE = re.compile(rf'^({_NAME})/(?:({_NAME})/)?({_NAME})$')


class DefinitionError(LookupError):
    """A type name is malformed or its definition/class is not installed."""


def split_type(type_name):
    """Split ``pkg/msg/Name`` (or ``pkg/Name``) into (pkg, 'msg', Name)."""
    match = _TYPE_RE.match(type_name)
    if not match:
        raise DefinitionError(f'not a ROS type name: {type_name!r} (expected pkg/msg/Name)')
    pkg, ns, name = match.groups()
    return pkg, ns or 'msg', name


def message_class(type_name):
    """Import the Python message class for ``type_name`` (e.g. sensor_msgs/msg/JointState)."""
    pkg, ns, name = split_type(type_name)
    try:
        module = importlib.import_module(f'{pkg}.{ns}')
        return getattr(module, name)
    except (ImportError, AttributeError) as exc:
        raise DefinitionError(f'message type {type_name} is not installed ({exc})') from exc


#: how far above an imported message package its prefix can be (lib/pythonX.Y/site-packages)
_PREFIX_DEPTH = 4


def _candidates(pkg, ns, name):
    """Yield the places a definition file may be: ament index first, then the module's prefix."""
    relative = os.path.join(ns, name + '.msg')
    try:
        yield os.path.join(get_package_share_directory(pkg), relative)
    except (PackageNotFoundError, ValueError, OSError):  # OSError: no AMENT_PREFIX_PATH
        pass
    try:
        module = importlib.import_module(pkg)
    except ImportError:
        return
    for folder in getattr(module, '__path__', ()):
        folder = os.path.abspath(folder)
        for _ in range(_PREFIX_DEPTH):
            folder = os.path.dirname(folder)
            yield os.path.join(folder, 'share', pkg, relative)


def definition_path(type_name):
    """Return the ``.msg`` file of ``type_name``; DefinitionError naming where it looked."""
    pkg, ns, name = split_type(type_name)
    tried = []
    for path in _candidates(pkg, ns, name):
        if os.path.isfile(path):
            return path
        if path not in tried:
            tried.append(path)
    where = ', '.join(tried) if tried else 'nowhere: not in the ament index, not importable'
    raise DefinitionError(f'no definition file for {type_name} (looked in {where})')


def _msg_text(type_name):
    path = definition_path(type_name)
    try:
        with open(path, encoding='utf-8') as stream:
            return stream.read()
    except OSError as exc:
        raise DefinitionError(f'definition file of {type_name} unreadable: {exc}') from exc


def field_types(text):
    """Return the field type names of a .msg text (array bounds stripped, in order)."""
    types = []
    for line in text.splitlines():
        line = line.split('#', 1)[0].strip()
        if not line:
            continue
        token = line.split()[0]
        token = token.split('[', 1)[0].split('<', 1)[0]
        types.append(token)
    return types


def dependencies(text, package):
    """Return the sorted non-primitive types a .msg text uses, as written (pkg/Name)."""
    deps = set()
    for token in field_types(text):
        if token in PRIMITIVES:
            continue
        deps.add(token if '/' in token else f'{package}/{token}')
    return sorted(deps)


def full_definition(type_name):
    """
    Return the concatenated ``ros2msg`` definition text of ``type_name``.

    Layout as rosbag2's local message definition source writes it: the root
    text, then for each dependency (depth-first) a newline, 80 ``=``, a
    newline, ``MSG: pkg/Name``, a newline and its text.
    """
    seen = set()

    def expand(name, depth):
        if depth <= 0:
            raise DefinitionError(f'definition of {type_name} nests too deeply')
        text = _msg_text(name)
        out = text
        for dep in dependencies(text, split_type(name)[0]):
            if dep in seen:
                continue
            seen.add(dep)
            out += f'\n{SEPARATOR}\nMSG: {dep}\n' + expand(dep, depth - 1)
        return out

    return expand(type_name, 50)


def starts_with_header(type_name):
    """Tell whether the type's first field is a std_msgs/Header (stamp readable from CDR)."""
    pkg = split_type(type_name)[0]
    types = field_types(_msg_text(type_name))
    if not types:
        return False
    first = types[0] if '/' in types[0] else f'{pkg}/{types[0]}'
    return first in ('std_msgs/Header', 'std_msgs/msg/Header')


def cdr_header_stamp_ns(data):
    """
    Read header.stamp (ns) from serialized CDR bytes of a Header-first message.

    The 4-byte encapsulation (0x0001 little / 0x0000 big endian) is followed
    by int32 sec and uint32 nanosec, both aligned. None when unreadable.
    """
    if len(data) < 12:
        return None
    fmt = '<iI' if data[1] == 1 else '>iI'
    sec, nsec = struct.unpack_from(fmt, data, 4)
    return sec * 1_000_000_000 + nsec
