"""
Declaring ROS parameters from specs and vetting run-time changes.

A spec is any object with the attributes of the core's ``ParamSpec``
(``name, type, default, description, min, max, read_only, choices``), so the
controller's parameters come from ``dlc_ros.core.config.PARAMETER_SPECS``
(single source of truth) and node-level ones from :class:`NodeParam`.
Descriptors carry the description (with units), the range
(FloatingPointRange / IntegerRange), the allowed choices (in
``additional_constraints``) and ``read_only`` for structural settings, which
rclpy then refuses to change after start.
"""

from dataclasses import dataclass
import math

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType, SetParametersResult)

_INT_LIMIT = 2 ** 62


@dataclass(frozen=True)
class NodeParam:
    """A node-level parameter spec (same attributes as the core's ParamSpec)."""

    name: str
    type: object
    default: object
    description: str
    min: object = None
    max: object = None
    read_only: bool = False
    choices: tuple = ()


def _kind(spec):
    """Return one of bool/int/float/str/int[]/float[]/str[] for a spec."""
    t, d = spec.type, spec.default
    names = {bool: 'bool', int: 'int', float: 'float', str: 'str'}
    if isinstance(t, str):
        aliases = {'double': 'float', 'integer': 'int', 'string': 'str', 'bool': 'bool',
                   'boolean': 'bool', 'double_array': 'float[]', 'integer_array': 'int[]',
                   'string_array': 'str[]'}
        t = aliases.get(t.lower(), t.lower())
        if t in _ROS_TYPES:
            return t
    if t in names:
        return names[t]
    if isinstance(d, bool):
        return 'bool'
    if isinstance(d, int):
        return 'int'
    if isinstance(d, float):
        return 'float'
    if isinstance(d, str):
        return 'str'
    if isinstance(d, (tuple, list)) and d:
        return _kind(NodeParam('', None, d[0], '')) + '[]'
    raise TypeError(f'parameter {spec.name!r}: cannot infer a ROS type from '
                    f'type={spec.type!r}, default={spec.default!r}')


_ROS_TYPES = {
    'bool': ParameterType.PARAMETER_BOOL, 'int': ParameterType.PARAMETER_INTEGER,
    'float': ParameterType.PARAMETER_DOUBLE, 'str': ParameterType.PARAMETER_STRING,
    'int[]': ParameterType.PARAMETER_INTEGER_ARRAY,
    'float[]': ParameterType.PARAMETER_DOUBLE_ARRAY,
    'str[]': ParameterType.PARAMETER_STRING_ARRAY,
}
_CASTS = {'bool': bool, 'int': int, 'float': float, 'str': str}


def ros_default(spec):
    """Return the spec's default converted to the ROS type (lists for arrays)."""
    kind = _kind(spec)
    if kind.endswith('[]'):
        return [_CASTS[kind[:-2]](v) for v in spec.default]
    return _CASTS[kind](spec.default)


def descriptor(spec):
    """Return the ParameterDescriptor (type, description, range, read_only) of a spec."""
    kind = _kind(spec)
    desc = ParameterDescriptor(name=spec.name, type=_ROS_TYPES[kind],
                               description=spec.description,
                               read_only=bool(spec.read_only))
    choices = tuple(getattr(spec, 'choices', ()) or ())
    if choices:
        desc.additional_constraints = 'one of: ' + ', '.join(str(c) for c in choices)
    lo, hi = getattr(spec, 'min', None), getattr(spec, 'max', None)
    if kind == 'float' and (lo is not None or hi is not None):
        desc.floating_point_range = [FloatingPointRange(
            from_value=-math.inf if lo is None else float(lo),
            to_value=math.inf if hi is None else float(hi), step=0.0)]
    elif kind == 'int' and (lo is not None or hi is not None):
        desc.integer_range = [IntegerRange(
            from_value=-_INT_LIMIT if lo is None else int(lo),
            to_value=_INT_LIMIT if hi is None else int(hi), step=1)]
    elif lo is not None or hi is not None:
        desc.additional_constraints += f' (elements in [{lo}, {hi}])'
    return desc


def declare(node, specs):
    """Declare every spec on ``node``; return {name: value} (arrays as tuples)."""
    out = {}
    for spec in specs:
        param = node.declare_parameter(spec.name, ros_default(spec), descriptor(spec))
        out[spec.name] = plain_value(param.value)
    return out


def plain_value(value):
    """Return a parameter value with arrays as tuples of Python scalars."""
    if isinstance(value, (list, tuple)) or hasattr(value, 'tolist'):
        return tuple(value.tolist() if hasattr(value, 'tolist') else value)
    return value


def check_choices(specs, changes):
    """Return a reason if a change is not among its spec's choices, else ''."""
    by_name = {s.name: s for s in specs}
    for name, value in changes.items():
        spec = by_name.get(name)
        choices = tuple(getattr(spec, 'choices', ()) or ()) if spec else ()
        if choices and value not in choices:
            return f'{name}={value!r} is not one of {list(choices)}'
    return ''


def vetting_callback(check):
    """
    Return an ``add_on_set_parameters_callback`` callback around ``check``.

    ``check({name: value})`` returns '' to accept or a reason to refuse; a
    refused request changes nothing (the last good set is kept).
    """
    def callback(params):
        changes = {p.name: plain_value(p.value) for p in params}
        try:
            reason = check(changes)
        except Exception as exc:  # noqa: BLE001 - any failure refuses the change
            reason = f'{type(exc).__name__}: {exc}'
        return SetParametersResult(successful=not reason, reason=reason or '')
    return callback
