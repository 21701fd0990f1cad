"""
Killed and cut recordings, signals, and non-MCAP input.

Documented behaviour (dlc_ros.recording.reader): a file without its summary
is read in order up to the last complete chunk; the recorder flushes every
``--flush-period`` s, so a SIGKILLed recorder loses at most that much.
"""

import os
import signal
import subprocess
import sys

from harness import NodeProcess, wait_for
from mcap.reader import make_reader
import pytest
from recording_support import ENV
from report_support import write_run
from rosbags.typesys import get_typestore, Stores
from sensor_msgs.msg import JointState

from dlc_ros.recording.reader import NotMcapError, read_recording


def test_cut_at_every_offset_recovers_a_growing_prefix(tmp_path):
    path = tmp_path / 'run.mcap'
    write_run(path, n=150, chunk_size=2048)
    blob = path.read_bytes()
    full = read_recording(path)
    # every topic of report_support.write_run has one message per step
    assert len(full.channels) == 7 and full.complete and full.recovered == 150 * 7
    previous = 0
    # (a cut inside the trailing magic keeps the whole footer: not a cut recording)
    for cut in range(16, len(blob) - 8, max(1, len(blob) // 40)):
        part = tmp_path / 'cut.mcap'
        part.write_bytes(blob[:cut])
        rec = read_recording(part)
        assert not rec.complete and rec.error
        assert previous <= rec.recovered <= full.recovered
        # What is recovered is exactly the start of the full recording.
        assert [m.data for m in rec.messages] == [m.data for m in full.messages[:rec.recovered]]
        previous = rec.recovered
    assert previous > 0
    with open(part, 'rb') as stream, pytest.raises(Exception):
        make_reader(stream).get_summary()  # a seeking reader needs the footer


def test_not_mcap_files(tmp_path):
    (tmp_path / 'empty.mcap').write_bytes(b'')
    (tmp_path / 'text.mcap').write_text('hello')
    for name, what in (('empty.mcap', 'empty'), ('text.mcap', 'not an MCAP'),
                       ('missing.mcap', 'cannot read')):
        with pytest.raises(NotMcapError, match=what):
            read_recording(tmp_path / name)
    proc = subprocess.run([sys.executable, '-m', 'dlc_ros.recording.replay_node',
                           str(tmp_path / 'text.mcap')], capture_output=True, text=True,
                          timeout=60, env={**os.environ, **ENV})
    assert proc.returncode == 1 and 'not an MCAP file' in proc.stderr
    assert 'Traceback' not in proc.stderr


def _publisher(ros, period=0.005):
    node = ros.node('js_pub')
    pub = node.create_publisher(JointState, '/js', 100)
    sent = []

    def tick():
        msg = JointState()
        msg.name = ['a']
        msg.position = [float(len(sent))]
        pub.publish(msg)
        sent.append(len(sent))

    node.create_timer(period, tick)
    return pub, sent


def _recovered(path):
    try:
        return read_recording(path).recovered
    except NotMcapError:  # not created yet
        return 0


def _positions(rec):
    store = get_typestore(Stores.ROS2_JAZZY)
    return [int(store.deserialize_cdr(m.data, 'sensor_msgs/msg/JointState').position[0])
            for m in rec.messages]


@pytest.mark.ros
def test_sigkilled_recorder_is_readable_to_last_flush(ros, tmp_path):
    path = tmp_path / 'killed.mcap'
    proc = NodeProcess('dlc_ros.recording.recorder_node',
                       ['--output', str(path), '--topics', '/js', '--flush-period', '0.2'],
                       env=ENV, log_path=tmp_path / 'rec.log')
    try:
        pub, sent = _publisher(ros)
        wait_for(lambda: _recovered(path) >= 40, 30,
                 'flushed messages in the file')
    finally:
        proc.kill()
    rec = read_recording(path)
    assert not rec.complete
    got = _positions(rec)
    # A gap-free prefix of the messages the recorder received (reliable, in order).
    assert got == list(range(got[0], got[0] + len(got))) and len(got) >= 40
    assert got[-1] < len(sent)


@pytest.mark.ros
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_signal_finishes_file_and_prints_counts(ros, tmp_path, sig):
    path = tmp_path / 'clean.mcap'
    log = tmp_path / 'rec.log'
    proc = NodeProcess('dlc_ros.recording.recorder_node',
                       ['--output', str(path), '--topics', '/js', '--flush-period', '0.1',
                        '--metadata', 'variant=region', 'lap_start=3.5'],
                       env=ENV, log_path=log)
    try:
        pub, sent = _publisher(ros)
        wait_for(lambda: _recovered(path) >= 20, 30,
                 'messages in the file')
    finally:
        assert proc.stop(sig=sig) == 0
    rec = read_recording(path)
    assert rec.complete and rec.metadata_dict('dlc_ros') == {'variant': 'region',
                                                             'lap_start': '3.5'}
    line = next(ln for ln in log.read_text().splitlines() if ln.strip().startswith('/js'))
    received, written = (int(v) for v in line.split()[1:3])
    assert received == written == rec.counts()['/js'] >= 20
    got = _positions(rec)
    assert got == list(range(got[0], got[0] + len(got)))
