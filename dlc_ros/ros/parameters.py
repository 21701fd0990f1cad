"""
Declaring ROS parameters from specs and vetting run-time changes.

Every parameter of every node is a :class:`dlc_ros.contract.ParamSpec`
(the controller's learning settings: ``dlc_ros.core.config.PARAMETER_SPECS``;
node settings: the nodes' own tables); :func:`descriptor` is the one
descriptor builder.  Descriptors carry the description (with units), the range
(FloatingPointRange / IntegerRange), the allowed choices (in
``additional_constraints``) and ``read_only`` for structural settings, which
rclpy then refuses to change after start.
"""

import math

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType, SetParametersResult)

from dlc_ros.contract import PARAM_TYPES

_INT_LIMIT = 2 ** 62

_ROS_TYPES = {
    'bool': ParameterType.PARAMETER_BOOL, 'integer': ParameterType.PARAMETER_INTEGER,
    'double': ParameterType.PARAMETER_DOUBLE, 'string': ParameterType.PARAMETER_STRING,
    'integer_array': ParameterType.PARAMETER_INTEGER_ARRAY,
    'double_array': ParameterType.PARAMETER_DOUBLE_ARRAY,
    'string_array': ParameterType.PARAMETER_STRING_ARRAY,
}


def ros_default(spec, default=None):
    """Return the spec's default (or ``default``) converted to the ROS type (lists for arrays)."""
    value = spec.default if default is None else default
    cast = PARAM_TYPES[spec.type]
    if spec.type.endswith('_array'):
        return [cast(v) for v in value]
    return cast(value)


def descriptor(spec):
    """Return the ParameterDescriptor (type, description, range, read_only) of a spec."""
    kind = spec.type
    desc = ParameterDescriptor(name=spec.name, type=_ROS_TYPES[kind],
                               description=spec.description,
                               read_only=bool(spec.read_only))
    choices = tuple(getattr(spec, 'choices', ()) or ())
    if choices:
        desc.additional_constraints = 'one of: ' + ', '.join(str(c) for c in choices)
    lo, hi = getattr(spec, 'min', None), getattr(spec, 'max', None)
    if kind == 'double' and (lo is not None or hi is not None):
        desc.floating_point_range = [FloatingPointRange(
            from_value=-math.inf if lo is None else float(lo),
            to_value=math.inf if hi is None else float(hi), step=0.0)]
    elif kind == 'integer' and (lo is not None or hi is not None):
        desc.integer_range = [IntegerRange(
            from_value=-_INT_LIMIT if lo is None else int(lo),
            to_value=_INT_LIMIT if hi is None else int(hi), step=1)]
    elif lo is not None or hi is not None:
        desc.additional_constraints += f' (elements in [{lo}, {hi}])'
    return desc


def declare(node, specs, defaults=None):
    """
    Declare every spec on ``node``; return {name: value} (arrays as tuples).

    ``defaults(spec)``: the default to declare instead of the spec's (for
    defaults known only at run time), or None for the spec's own.
    """
    out = {}
    for spec in specs:
        default = defaults(spec) if defaults else None
        param = node.declare_parameter(spec.name, ros_default(spec, default),
                                       descriptor(spec))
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
