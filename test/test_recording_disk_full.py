"""
The recorder on a full disk (docs/faults.md row N6, issue 17 item 5).

Two levels: the sink with a write error injected below it (a file that
raises ENOSPC after a byte budget, as a full disk does: always runs), and
the ``recorder`` executable writing onto a real 1 MiB tmpfs while the
simulator and the controller track (needs root to mount; skipped with the
reason otherwise).  Both check that everything flushed before the error
reads back, message by message and without a gap.
"""

import errno
import io
import os
import subprocess
import time

from faults_support import PERIOD, stamp_sec
from harness import NodeProcess, wait_for
import numpy as np
import pytest
from recording_support import ENV
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from dlc_ros.recording import mcap_sink
from dlc_ros.recording.reader import read_recording

pytest_plugins = ('faults_support',)  # fixtures make_loop, home_weights


class _FullDisk(io.RawIOBase):
    """A raw file that takes ``budget`` bytes, then fails as a full disk does."""

    def __init__(self, path, budget):
        self._f = open(path, 'wb', buffering=0)
        self.budget = budget

    def writable(self):
        return True

    def seekable(self):
        return True

    def seek(self, offset, whence=io.SEEK_SET):
        return self._f.seek(offset, whence)  # the mcap writer asks for tell()

    def tell(self):
        return self._f.tell()

    def write(self, data):
        room = self.budget
        if room <= 0:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        n = self._f.write(bytes(data[:room]))  # a partial write first, like the kernel
        self.budget -= n
        return n

    def close(self):
        self._f.close()
        super().close()


def _payload(i):
    msg = Float64MultiArray()
    msg.data = [float(i)] + list(np.random.default_rng(i).random(500))  # poorly compressible
    return serialize_message(msg)


def test_sink_write_error_keeps_flushed_part_readable(tmp_path, monkeypatch):
    path = tmp_path / 'full.mcap'
    monkeypatch.setattr(mcap_sink, 'open', lambda p, mode: io.BufferedWriter(
        _FullDisk(p, 200_000)), raising=False)
    errors = []
    sink = mcap_sink.McapSink(path, chunk_size=16_384, flush_period=0.02,
                              on_error=errors.append)
    channel = sink.add_channel('/filler', 'std_msgs/msg/Float64MultiArray',
                               'float64[] data', '')
    i = 0
    while sink.error is None and i < 5000:
        assert sink.put(channel, i, i, _payload(i))
        i += 1
        if i % 20 == 0:
            wait_for(lambda: sink.queued == 0 or sink.error is not None, 5.0, 'the writer')
    assert sink.error is not None and sink.error.errno == errno.ENOSPC, 'disk never filled'
    wait_for(lambda: errors, 5.0, 'on_error')
    assert len(errors) == 1
    assert sink.put(channel, i, i, _payload(i)) is False  # dropped, no exception
    with pytest.raises(RuntimeError, match='No space left'):
        sink.close()
    rec = read_recording(path)
    values = [deserialize_message(m.data, Float64MultiArray).data[0] for m in rec.messages]
    print(f'{i} messages queued, {len(values)} read back from the first 200000 bytes')
    assert not rec.complete and len(values) >= 20  # ~4 kB each: 200 kB hold at most ~50
    assert values == [float(k) for k in range(len(values))]  # in order, no gap


@pytest.fixture
def tiny_tmpfs(tmp_path):
    """Mount a 1 MiB tmpfs (root only); skip with the reason when that is not possible."""
    mnt = tmp_path / 'tiny'
    mnt.mkdir()
    if os.geteuid() != 0:
        pytest.skip('mounting a tmpfs needs root; the injected-error test covers the sink')
    proc = subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=1m', 'tmpfs', str(mnt)],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.skip(f'cannot mount a tmpfs here: {proc.stderr.strip()}')
    try:
        yield mnt
    finally:
        subprocess.run(['umount', '-l', str(mnt)], capture_output=True)


@pytest.mark.ros
def test_recorder_on_full_disk_errors_once_exits_nonzero_loop_unaffected(
        make_loop, tiny_tmpfs, tmp_path):
    path = tiny_tmpfs / 'run.mcap'
    log = tmp_path / 'recorder.log'
    loop = make_loop()
    filler = loop.probe.create_publisher(Float64MultiArray, '/filler', 10)
    rec = NodeProcess('dlc_ros.recording.recorder_node', env=ENV, log_path=str(log), args=[
        '--output', str(path), '--flush-period', '0.2', '--topics', '/joint_states',
        '/forward_velocity_controller/commands', '/filler'])
    try:
        loop.send_move(duration=2.0)
        loop.tracking()
        msg = Float64MultiArray()
        for i in range(1000):  # 8 kB of random doubles each: 8 MB, more than the disk holds
            if not rec.alive():
                break
            msg.data = [float(i)] + list(np.random.default_rng(i).random(1000))
            filler.publish(msg)
            time.sleep(0.01)
        wait_for(lambda: not rec.alive(), 30.0, 'the recorder to exit on the full disk')
        code = rec.stop()
        n_cmd = len(loop.commands)
        t_sim = loop.sim_time()
        loop.run_for(1.0)  # simulator and controller go on without the recorder
        assert loop.sim_time() > t_sim + 0.5 and len(loop.commands) > n_cmd + 20
        loop.assert_commands_safe()
    finally:
        rec.stop()
    text = log.read_text()
    errors = [ln for ln in text.splitlines() if '[ERROR]' in ln]
    print('\n'.join(errors))
    assert code == 1, text[-2000:]
    assert len(errors) == 1 and 'No space left on device' in errors[0], text[-2000:]
    assert 'Traceback' not in text
    recording = read_recording(path)
    stamps = [stamp_sec(deserialize_message(m.data, JointState))
              for m in recording.messages if m.topic == '/joint_states']
    assert len(stamps) > 10, recording.counts()
    assert np.all(np.round(np.diff(stamps) / PERIOD) == 1)  # every one decodes, no gap
