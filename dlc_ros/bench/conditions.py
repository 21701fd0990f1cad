"""
Sensing conditions of the benchmark and the experiment (issue 14).

A condition is what the cell measures and holds, not a controller setting:
the simulator's sensor model (sim_bridge.sensor_model), an unknown tool
grasped during the run, and how the controller takes its pose in
(``pose_matching``: one step per pose, on the joint state of its stamp,
dlc_ros.core.pose_matching; off = one step per joint state with the pose of
the same stamp, today's behaviour).  The deep controllers' gains are the
same in every condition.

- ``ideal``: the exact tool0 pose at the joint-state rate (500 Hz), no tool;
- ``camera``: sigma = 0.2 mm per axis, 60 Hz, 30 ms latency;
- ``tool``: ideal sensing, a 0.15 m tool (along the tool0 z axis) grasped at
  the start of lap 2: the measured and controlled point jumps to its tip;
- ``camera+tool``: both.
"""

import collections

#: sensor: sim sensor settings; tool: tool_offset grasped at the start of lap 2 (or None);
#: pose_matching: the controller's pose input mode; pose_max_age: its staleness bound (s).
Condition = collections.namedtuple('Condition', 'name sensor tool pose_matching pose_max_age')

CAMERA = dict(pose_noise_std=0.0002, pose_rate=60.0, pose_latency=0.030)
TOOL = (0.0, 0.0, 0.15)
#: lap (1-based) at whose start the tool is grasped
TOOL_LAP = 2

CONDITIONS = {
    'ideal': Condition('ideal', {}, None, False, 0.05),
    # 0.1 s: a held pose is up to latency + 1 / rate + one period (49 ms) old
    'camera': Condition('camera', dict(CAMERA), None, True, 0.1),
    'tool': Condition('tool', {}, TOOL, False, 0.05),
    'camera+tool': Condition('camera+tool', dict(CAMERA), TOOL, True, 0.1),
}

NAMES = tuple(CONDITIONS)


def get(name):
    """Return the Condition ``name`` or raise ValueError naming the choices."""
    try:
        return CONDITIONS[name]
    except KeyError:
        raise ValueError(f'unknown condition {name!r}; choose from {", ".join(NAMES)}') \
            from None


def describe(cond):
    """Return a one-line description of ``cond`` (for reports and tables)."""
    parts = []
    s = cond.sensor
    if s:
        parts.append(f'pose sigma {s["pose_noise_std"] * 1e3:g} mm, {s["pose_rate"]:g} Hz, '
                     f'{s["pose_latency"] * 1e3:g} ms late')
    else:
        parts.append('exact pose at the joint-state rate')
    if cond.tool:
        parts.append(f'{cond.tool[2]:g} m tool grasped at lap {TOOL_LAP}')
    if cond.pose_matching:
        parts.append('pose matched by stamp')
    return f'{cond.name}: ' + '; '.join(parts)
