"""docs/interface.md and docs/foxglove_layout.json agree with the code they describe."""

import json
import os
import re

from dlc_ros.core.config import ControllerConfig
from dlc_ros.core.controller import DeepJacobianController
from dlc_ros.ros import controller_params as cp
from dlc_ros.contract import contract_topics, TRAJECTORY
from dlc_ros.ros.topics import message_type
from dlc_ros.tools import param_tables
from sim_bridge.sim_params import SIM_PARAMS

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _read(*parts):
    with open(os.path.join(REPO, *parts), encoding='utf-8') as stream:
        return stream.read()


def test_interface_doc_lists_every_topic_service_and_parameter():
    doc = _read('docs', 'interface.md')
    for topic in contract_topics(2):
        name = topic.name.replace('/l2', '/l<N>').replace('/l1', '/l<N>')
        assert f'`{name}`' in doc, topic
    for service in ('/dlc_controller/pause', '/dlc_controller/reset_learning',
                    '/dlc_controller/save_weights', '/dlc_controller/load_weights',
                    '/sim/reset', '/dlc_trajectory/start'):
        assert f'`{service}`' in doc, service
    for spec in list(cp.ALL_SPECS) + list(SIM_PARAMS):
        assert f'| `{spec.name}` |' in doc, spec.name
    # defaults, ranges and descriptions are the declared ones
    assert param_tables.tables() in doc, (
        'parameter tables out of date: python -m dlc_ros.tools.param_tables --write '
        'docs/interface.md')
    assert 'controller\'s clock' in doc and 'use_sim_time' in doc
    from dlc_ros.contract import Status
    for status in Status:
        assert f'| `{status.name}` ({status.value}) | {status.level} |' in doc, status


def test_readme_points_at_the_interface_doc_and_cites_no_missing_file():
    readme = _read('README.md')
    assert 'docs/interface.md' in readme
    for path in set(re.findall(r'`((?:docs|config|scripts)/[^`* ]+)`', readme)):
        assert os.path.exists(os.path.join(REPO, path)), path
    assert 'DESIGN.md' not in readme or os.path.exists(os.path.join(REPO, 'DESIGN.md'))


def _resolve(message, path):
    """Follow a Foxglove message path (fields and [i]) on a message instance."""
    value = message
    for part in re.findall(r'\.([A-Za-z_]\w*)|\[(\d+)\]', path):
        field, index = part
        value = getattr(value, field) if field else value[int(index)]
    return value


def test_foxglove_layout_uses_contract_topics_and_real_fields():
    layout = json.loads(_read('docs', 'foxglove_layout.json'))
    panels = layout['configById']
    kinds = {key.split('!')[0] for key in panels}
    assert {'3D', 'Plot', 'DiagnosticSummary', 'DiagnosticStatusPanel'} <= kinds
    topics = {t.name: t for t in contract_topics(2) if t != TRAJECTORY}
    scene = panels['3D!dlcscene']
    assert scene['followTf'] == 'base'
    assert {'/sim/markers', '/dlc_controller/markers'} <= set(scene['topics'])
    assert set(scene['topics']) <= set(topics)
    labels = DeepJacobianController(ControllerConfig()).learning_state_labels()
    for key, panel in panels.items():
        for entry in panel.get('paths', []):
            path = entry['value']
            topic = next(t for t in sorted(topics, key=len, reverse=True)
                         if path.startswith(t + '.'))
            rest = path[len(topic):]
            msg = message_type(topics[topic])()
            if topic.endswith('learning_state_stamped'):
                msg.name = labels
                msg.position = [0.0] * len(labels)
                index = int(re.search(r'\[(\d+)\]', rest).group(1))
                assert labels[index] == entry['label'], (labels, entry)
            assert isinstance(_resolve(msg, rest), float), path
            assert entry['timestampMethod'] == 'headerStamp' and hasattr(msg, 'header')
    ctrl = panels['DiagnosticStatusPanel!dlcctrl']
    assert ctrl['selectedName'] == 'dlc_controller: deep Jacobian controller'
