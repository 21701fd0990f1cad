"""
The sensing condition of an experiment run (``experiment --condition``).

Turns a condition of :mod:`dlc_ros.bench.conditions` into what the ROS
processes need: sim parameters (the sensor model), controller parameters
(``pose_matching``, ``pose_max_age``, ``pose_noise_std``), the recording's metadata (the report
prints the condition in its figures) and timed simulator parameter updates
(the tool grasped at the start of lap 2 is a run-time ``tool_offset`` change
of the ``sim`` node, sent by the experiment when /clock reaches that time).
"""

from dlc_ros.bench import conditions


def _value(v):
    """Return v as a --ros-args value (floats keep a '.': 60 would be an INTEGER)."""
    if isinstance(v, (list, tuple)):
        return '[' + ','.join(repr(float(x)) for x in v) + ']'
    return repr(float(v)) if isinstance(v, float) else str(v)


def condition_args(name, lap_start, lap_period):
    """
    Return (metadata dict, controller ros args, sim ros args, sim events) of ``name``.

    Sim events: a list of (simulated time s, {parameter: value}) to set on ``/sim``.
    """
    cond = conditions.get(name)
    meta = {'condition': cond.name, 'condition_description': conditions.describe(cond)}
    sim_args = [a for k, v in cond.sensor.items() for a in ('-p', f'{k}:={_value(v)}')]
    ctrl_args = []
    if cond.pose_matching:
        ctrl_args = ['-p', 'pose_matching:=true',
                     '-p', f'pose_max_age:={_value(cond.pose_max_age)}']
    noise = cond.sensor.get('pose_noise_std', 0.0)
    if noise:  # what a user would read off the sensor's datasheet (A4 uses it)
        ctrl_args += ['-p', f'pose_noise_std:={_value(float(noise))}']
    events = []
    if cond.tool is not None:
        t_grasp = lap_start + (conditions.TOOL_LAP - 1) * lap_period
        events.append((t_grasp, {'tool_offset': [float(v) for v in cond.tool]}))
        meta['tool_offset'] = _value(cond.tool)
        meta['tool_grasp_time'] = f'{t_grasp:.9f}'
    return meta, ctrl_args, sim_args, events
