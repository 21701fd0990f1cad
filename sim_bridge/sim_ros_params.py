"""Declare the ``sim`` node's ROS parameters from :data:`sim_params.SIM_PARAMS`."""

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

from sim_bridge.sim_params import default_value, SIM_PARAMS


def descriptor(spec):
    """Return the ParameterDescriptor (description, range, read_only) of ``spec``."""
    desc = ParameterDescriptor(description=spec.description, read_only=spec.read_only)
    if spec.choices:
        desc.additional_constraints = 'one of: ' + ', '.join(spec.choices)
    if isinstance(spec.default, bool) or spec.min is None:
        return desc
    if isinstance(spec.default, int):
        desc.integer_range = [IntegerRange(from_value=spec.min, to_value=spec.max, step=0)]
    else:
        desc.floating_point_range = [FloatingPointRange(
            from_value=float(spec.min), to_value=float(spec.max), step=0.0)]
    return desc


def declare_all(node):
    """Declare every parameter on ``node`` (``robot`` first); return a dict name -> value."""
    values = {}
    for spec in SIM_PARAMS:
        default = default_value(spec, values.get('robot', spec.default))
        param = node.declare_parameter(spec.name, default, descriptor(spec))
        value = param.value
        if isinstance(value, (list, tuple)) or hasattr(value, 'tolist'):
            value = [float(v) for v in value]
        values[spec.name] = value
    return values
