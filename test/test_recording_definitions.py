"""
Message definitions without AMENT_PREFIX_PATH, and no silent empty recording.

ROS wheels in a venv whose prefix is not on AMENT_PREFIX_PATH: the recorder
finds ``share/<pkg>/msg`` next to the imported message packages, so the
file's schemas are complete and another reader decodes it.
"""

import os
import subprocess
import sys

from harness import NodeProcess, wait_for
import pytest
from recording_support import ENV
from rosbags.typesys import get_typestore, Stores
from rosbags.typesys.msg import get_types_from_msg
from sensor_msgs.msg import JointState

from dlc_ros.recording import msgdefs
from dlc_ros.recording.reader import NotMcapError, read_recording
from dlc_ros.recording.recorder import Recorder, TopicCount
from dlc_ros.recording.recorder_node import check_result

NO_AMENT = {**ENV, 'AMENT_PREFIX_PATH': ''}
TYPE = 'sensor_msgs/msg/JointState'


def test_definitions_found_next_to_the_imported_packages():
    code = ('from dlc_ros.recording import msgdefs\n'
            f'print(msgdefs.definition_path({TYPE!r}))\n'
            f'print(msgdefs.full_definition({TYPE!r}), end="")\n')
    out = subprocess.run([sys.executable, '-c', code], env={**os.environ, **NO_AMENT},
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    path, text = out.stdout.split('\n', 1)
    assert path.endswith(os.path.join('share', 'sensor_msgs', 'msg', 'JointState.msg'))
    assert text == msgdefs.full_definition(TYPE)
    assert 'MSG: std_msgs/Header' in text and 'MSG: builtin_interfaces/Time' in text


def test_a_missing_definition_names_where_it_looked():
    with pytest.raises(msgdefs.DefinitionError, match='looked in .*NoSuch.msg'):
        msgdefs.definition_path('std_msgs/msg/NoSuch')


def test_an_empty_file_is_an_error_when_topics_were_skipped(capsys):
    none = {'/js': TopicCount(TYPE, 0, 0)}
    assert check_result('a.mcap', none, {'/x': 'no definition file for x/msg/Y'}) == 1
    err = capsys.readouterr().err
    assert 'not recorded: /x: no definition file' in err and 'holds no message' in err
    assert check_result('a.mcap', none, {}) == 0
    assert 'warning: a.mcap holds no message' in capsys.readouterr().err
    some = {'/js': TopicCount(TYPE, 3, 3)}
    assert check_result('a.mcap', some, {'/x': 'why'}) == 0
    assert 'not recorded: /x: why' in capsys.readouterr().err


@pytest.mark.ros
def test_recorder_skips_a_topic_without_definition_and_says_why(ros, tmp_path, monkeypatch):
    def missing(type_name):
        raise msgdefs.DefinitionError(f'no definition file for {type_name} (test)')

    monkeypatch.setattr(msgdefs, 'full_definition', missing)
    pub = ros.node('pub').create_publisher(JointState, '/js', 10)
    rec = Recorder(ros.node('rec'), tmp_path / 'r.mcap', topics=['/js'],
                   discovery_period=0.1).start()
    wait_for(lambda: rec.skipped(), 10, 'the topic skipped')
    pub.publish(JointState())
    assert rec.stop() == {}
    assert 'no definition file for sensor_msgs/msg/JointState' in rec.skipped()['/js']


def _written(path):
    try:
        return read_recording(path).recovered
    except NotMcapError:
        return 0


@pytest.mark.ros
def test_recorder_without_ament_prefix_path_records_decodable_messages(ros, tmp_path):
    path = tmp_path / 'run.mcap'
    log = tmp_path / 'rec.log'
    proc = NodeProcess('dlc_ros.recording.recorder_node',
                       ['--output', str(path), '--topics', '/js', '--flush-period', '0.1'],
                       env=NO_AMENT, log_path=log)
    node = ros.node('js_pub')
    pub = node.create_publisher(JointState, '/js', 10)

    def tick():
        msg = JointState(name=['a'], position=[1.5])
        pub.publish(msg)

    node.create_timer(0.01, tick)
    try:
        wait_for(lambda: _written(path) >= 10, 30, 'messages in the file')
    finally:
        assert proc.stop() == 0, log.read_text()
    run = read_recording(path)
    (channel,) = run.channels.values()
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(run.schemas[channel.schema_id].data.decode(), TYPE))
    msg = store.deserialize_cdr(run.messages[0].data, TYPE)
    assert list(msg.name) == ['a'] and list(msg.position) == [1.5]
    assert 'not recorded' not in log.read_text()
