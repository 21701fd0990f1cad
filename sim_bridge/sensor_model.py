"""
Sensor and tool model of the simulator (no rclpy, no MuJoCo).

What a real cell measures instead of the exact tool0 pose at the joint-state
rate (issue 14): an external sensor (camera, motion capture, laser tracker)
that is noisy, slower and late, and a tool of unknown length.

* ``tool_offset`` [x, y, z] (m, tool0 frame): the measured and controlled
  point is the tool tip p_tip = p_tool0 + R_tool0 offset (orientation that of
  tool0).  It may change at run time (grasping a tool).
* ``pose_rate`` (Hz, 0 = every control period): the tip is sampled at the
  first control period at or after each multiple of 1 / pose_rate.
* ``pose_latency`` (s): a sample is stamped with its measurement time and
  released (published) round(pose_latency / period) periods later.
* ``pose_noise_std`` (m): Gaussian noise per axis on every sample (seeded).
* ``pose_delay_steps`` (fault injection, kept from before): the sample is
  released that many periods late *and stamped as fresh*, so a consumer
  cannot see the delay.  At reset that many copies of the first sample are
  queued so a pose exists from the first period on.
* ``joint_noise_std`` (rad): Gaussian noise on the published joint
  positions (velocities and efforts exact).

Defaults (all zero) give today's ideal measurement: the exact tool0 pose of
every period, stamped like the joint state.
"""

import collections
import math

import numpy as np

#: One released pose: measurement stamp (control periods), position (3,), quat xyzw (4,).
PoseSample = collections.namedtuple('PoseSample', 'stamp_step position quaternion')

#: Settings of the model and their defaults.
DEFAULTS = dict(pose_noise_std=0.0, pose_rate=0.0, pose_latency=0.0, pose_delay_steps=0,
                tool_offset=(0.0, 0.0, 0.0), joint_noise_std=0.0)

#: Largest accepted |tool_offset| component, m.
MAX_TOOL_OFFSET = 1.0


def check_settings(settings, period):
    """Return why ``settings`` (a dict of DEFAULTS keys) are not acceptable, or None."""
    for name in ('pose_noise_std', 'pose_rate', 'pose_latency', 'joint_noise_std'):
        v = settings[name]
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0.0):
            return f'{name} must be finite and >= 0, got {v!r}'
    d = settings['pose_delay_steps']
    if int(d) != d or d < 0:
        return f'pose_delay_steps must be an integer >= 0, got {d!r}'
    rate, state_rate = settings['pose_rate'], 1.0 / period
    if rate > state_rate * (1.0 + 1e-9):
        return (f'pose_rate = {rate:g} Hz exceeds the joint-state rate {state_rate:g} Hz '
                '(publish_rate); use 0 for one pose per period')
    offset = np.asarray(settings['tool_offset'], dtype=float)
    if offset.shape != (3,) or not np.all(np.isfinite(offset)):
        return f'tool_offset needs 3 finite values [x, y, z] m, got {settings["tool_offset"]!r}'
    if np.any(np.abs(offset) > MAX_TOOL_OFFSET):
        return f'tool_offset components must be within +-{MAX_TOOL_OFFSET} m, got {offset}'
    return None


def tip_position(tool0_position, tool0_matrix, offset):
    """Return p_tool0 + R offset (3,): the tool tip in ``base`` (R = 3x3 row-major (9,))."""
    return tool0_position + np.reshape(tool0_matrix, (3, 3)) @ offset


class SensorModel:
    """
    The pose and joint measurements of :class:`sim_bridge.sim_core.ArmSim`.

    :param period: control period (s), the joint-state period.
    :param seed: seed of the noise (pose and joints use separate streams).
    :param settings: keys of :data:`DEFAULTS`.
    """

    def __init__(self, period, seed=0, **settings):
        self.period = float(period)
        self.seed = int(seed)
        self.settings = dict(DEFAULTS)
        self._queue = collections.deque()
        self.configure(**settings)
        self.reseed()

    # -------------------------------------------------------------- settings
    def configure(self, **changes):
        """Change settings (ValueError naming the problem; nothing changes then)."""
        unknown = set(changes) - set(DEFAULTS)
        if unknown:
            raise ValueError(f'unknown sensor setting(s) {sorted(unknown)}; '
                             f'choose from {sorted(DEFAULTS)}')
        new = dict(self.settings, **changes)
        reason = check_settings(new, self.period)
        if reason:
            raise ValueError(reason)
        delay_changed = int(new['pose_delay_steps']) != int(self.settings['pose_delay_steps'])
        self.settings = new
        self.tool_offset = np.asarray(new['tool_offset'], dtype=float).copy()
        self.latency_steps = int(round(new['pose_latency'] / self.period))
        self.delay_steps = int(new['pose_delay_steps'])
        self._rate_per_step = new['pose_rate'] * self.period  # samples per period
        return delay_changed

    # ------------------------------------------------------------- lifecycle
    def reseed(self):
        """Restart both noise streams from the seed (sim reset: same noise again)."""
        self._pose_rng = np.random.default_rng([self.seed, 0])
        self._joint_rng = np.random.default_rng([self.seed, 1])

    def restart(self, step, position, quaternion):
        """
        Forget queued samples and sample at ``step`` (reset or a changed delay).

        With ``pose_delay_steps`` = d the first sample is queued d + 1 times,
        stamped step .. step + d, so a (stale, fresh-looking) pose is
        released from the first period on, as before the rate/latency model.
        """
        self._queue.clear()
        self.released = []
        self.latest = None
        self._last_bucket = None
        first = self._noisy(position)
        for k in range(self.delay_steps):
            self._queue.append((step + k + self.latency_steps, step + k, first, quaternion))
        self.sample(step, position, quaternion, first)

    # ------------------------------------------------------------- measuring
    def sample(self, step, position, quaternion, measured=None):
        """
        Measure at control period ``step`` if it is a sampling instant; release due samples.

        position (3,) is the exact tool tip, quaternion (4,) xyzw its
        orientation.  After the call :attr:`released` lists the PoseSample(s)
        to publish with this period's joint state (usually zero or one).
        """
        if self._is_sampling_instant(step):
            pos = self._noisy(position) if measured is None else measured
            self._queue.append((step + self.delay_steps + self.latency_steps,
                                step + self.delay_steps, pos, np.array(quaternion, float)))
        out = []
        while self._queue and self._queue[0][0] <= step:
            _, stamp, pos, quat = self._queue.popleft()
            out.append(PoseSample(stamp, pos, quat))
        self.released = out
        if out:
            self.latest = out[-1]
        return out

    def joint_positions(self, q):
        """Return the published joint positions: q plus noise of ``joint_noise_std``."""
        std = self.settings['joint_noise_std']
        if std > 0.0:
            return q + self._joint_rng.normal(0.0, std, np.shape(q))
        return q

    def _is_sampling_instant(self, step):
        if self._rate_per_step <= 0.0:
            return True
        # index of the 1 / pose_rate interval this period starts in (1e-9: round-off)
        bucket = math.floor(step * self._rate_per_step + 1e-9)
        if bucket == self._last_bucket:
            return False
        self._last_bucket = bucket
        return True

    def _noisy(self, position):
        pos = np.array(position, dtype=float)
        std = self.settings['pose_noise_std']
        if std > 0.0:
            pos += self._pose_rng.normal(0.0, std, 3)
        return pos
