"""Declare the ``sim`` node's ROS parameters from :data:`sim_params.SIM_PARAMS`."""

from dlc_ros.ros.parameters import declare
from sim_bridge.sim_params import default_value, SIM_PARAMS


def declare_all(node):
    """
    Declare every parameter on ``node`` (``robot`` first); return a dict name -> value.

    Defaults that depend on the arm (the home pose) follow the declared robot.
    """
    values = declare(node, SIM_PARAMS[:1])
    values.update(declare(node, SIM_PARAMS[1:],
                          defaults=lambda spec: default_value(spec, values['robot'])))
    return {k: list(v) if isinstance(v, tuple) else v for k, v in values.items()}
