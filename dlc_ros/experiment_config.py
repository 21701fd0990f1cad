"""
The experiment's controller settings: one loader for ``experiment`` and ``benchmark``.

A variant's settings are its paper file ``config/<variant>.yaml`` with
``config/experiment_<variant>.yaml`` applied on top (the same two
``--params-file`` the experiment passes to the controller, later wins), both
found through :mod:`dlc_ros.resources`.
"""

from dlc_ros.core.config import ControllerConfig, PARAMETER_SPECS
from dlc_ros.resources import config_file, read_params

VARIANTS = ('region', 'tracking')

#: the settings ``benchmark`` prints as "the gains it ran with"
GAIN_NAMES = ('eta', 'eta_mode', 'alpha_module_input', 'alpha_module_output',
              'alpha_tracking_input', 'alpha_tracking_output', 'beta_module_input',
              'beta_module_output', 'beta_tracking_input', 'beta_tracking_output',
              'kp_initial', 'kp_final', 'kp_ramp_duration', 'ks', 'ksl',
              'robust_boundary_layer', 'robust_layer_steps',
              'max_joint_velocity', 'weight_step', 'weight_rate_limit', 'learning_gain_limit',
              'learning_error_limit', 'learning_step_exponent')


def params_files(variant):
    """Return the params files of ``variant`` in the order they apply."""
    if variant not in VARIANTS:
        raise ValueError(f'unknown variant {variant!r}; choose from {list(VARIANTS)}')
    return [config_file(f'{variant}.yaml'), config_file(f'experiment_{variant}.yaml')]


def params(variant):
    """Return the merged ``dlc_controller`` parameters of ``variant`` (a dict)."""
    merged = {}
    for path in params_files(variant):
        merged.update(read_params(path))
    return merged


def controller_config(variant):
    """Return the validated ControllerConfig the experiment runs ``variant`` with."""
    core = {s.name for s in PARAMETER_SPECS}
    config = ControllerConfig.from_dict({k: v for k, v in params(variant).items()
                                         if k in core})
    config.validate()
    return config


def gains(config):
    """Return {name: value} of GAIN_NAMES in ``config`` (a ControllerConfig)."""
    values = config.to_dict()
    return {name: values[name] for name in GAIN_NAMES if name in values}


def gains_line(config):
    """Return the gains of ``config`` as one ``name=value`` line."""
    return ', '.join(f'{k}={v:g}' if isinstance(v, float) else f'{k}={v}'
                     for k, v in gains(config).items())
