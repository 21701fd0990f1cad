"""Replay republishes the recorded bytes in order, with the recorded spacing (loosely)."""

import os
import subprocess
import sys
import threading
import time

from geometry_msgs.msg import Vector3Stamped
from harness import wait_for
import pytest
from recording_support import ENV
from report_support import write_run
from rosgraph_msgs.msg import Clock

from dlc_ros.recording.reader import read_recording
from dlc_ros.recording.replay import Replayer

pytestmark = pytest.mark.ros
ERR = '/dlc_controller/tracking_error'


def _raw_collector(node, topic, msg_type=Vector3Stamped):
    got, lock = [], threading.Lock()

    def callback(data):
        with lock:
            got.append((time.monotonic(), data))

    node.create_subscription(msg_type, topic, callback, 200, raw=True)
    return got


def test_replay_order_content_and_spacing(ros, tmp_path):
    path = tmp_path / 'run.mcap'
    write_run(path, n=100, dt=0.01)  # 0.99 s recorded
    recorded = [m.data for m in read_recording(path, topics=[ERR]).messages]
    probe = ros.node('probe')
    got = _raw_collector(probe, ERR)
    rp = Replayer(ros.node('replay'), path, rate=2.0, topics=[ERR])
    assert rp.topics == [ERR] and rp.duration == pytest.approx(0.99)
    assert rp.wait_for_subscribers(10.0)
    counts = rp.play()
    assert counts == {ERR: 100}
    wait_for(lambda: len(got) == 100, 10, 'every replayed message')
    assert [d for _, d in got] == recorded
    span = got[-1][0] - got[0][0]
    assert 0.2 < span < 3.0, f'replay of 0.99 s at rate 2 took {span:.3f} s'


def test_start_offset_loop_and_clock(ros, tmp_path):
    path = tmp_path / 'run.mcap'
    data = write_run(path, n=60, dt=0.01)
    node = ros.node('replay')
    late = Replayer(node, path, start=0.3)
    expected = int((data['t'] >= data['t'][0] + 0.3 - 1e-9).sum())
    assert sum(1 for m in late.messages if m.topic == ERR) == expected
    probe = ros.node('probe')
    ticks = _raw_collector(probe, '/clock', Clock)
    errors = _raw_collector(probe, ERR)
    rp = Replayer(node, path, rate=4.0, topics=[ERR], clock=True, clock_rate=1000.0)
    assert rp.wait_for_subscribers(10.0)
    rp.play()
    wait_for(lambda: len(errors) == 60 and len(ticks) >= 50, 10, 'messages and /clock')
    from rclpy.serialization import deserialize_message
    stamps = [deserialize_message(d, Clock).clock for _, d in ticks]
    ns = [s.sec * 10**9 + s.nanosec for s in stamps]
    assert ns == sorted(ns) and ns[0] == int(round(data['t'][0] * 1e9))


def test_replay_cli_plays_and_exits(ros, tmp_path):
    path = tmp_path / 'run.mcap'
    write_run(path, n=50, dt=0.01)
    got = _raw_collector(ros.node('probe'), ERR)
    proc = subprocess.run(
        [sys.executable, '-m', 'dlc_ros.recording.replay_node', str(path), '--rate', '4',
         '--topics', ERR, '--wait-subscribers', '10'],
        capture_output=True, text=True, timeout=120, env={**os.environ, **ENV})
    assert proc.returncode == 0, proc.stderr
    assert f'{ERR}: 50' in proc.stdout
    wait_for(lambda: len(got) == 50, 10, 'replayed messages')
    assert [d for _, d in got] == [m.data for m in read_recording(path, topics=[ERR]).messages]
