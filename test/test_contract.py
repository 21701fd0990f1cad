"""The contract (dlc_ros.contract) is the only place a topic name is spelled out."""

import ast
import pathlib

import pytest

from dlc_ros import contract
from dlc_ros.ros import topics

ROOT = pathlib.Path(__file__).resolve().parents[1]
SOURCES = sorted(p for d in ('dlc_ros', 'sim_bridge') for p in (ROOT / d).rglob('*.py'))


def _string_constants(tree):
    """Yield (line, value) of every str constant that is not a docstring."""
    docstrings = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                docstrings.add(id(body[0].value))
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) \
                and id(node) not in docstrings:
            yield node.lineno, node.value


def test_no_topic_name_is_spelled_outside_the_contract():
    names = {t.name for t in contract.contract_topics(3)}
    found = []
    for path in SOURCES:
        if path.name == 'contract.py':
            continue
        for line, value in _string_constants(ast.parse(path.read_text())):
            if value in names or value.startswith(contract.ESTIMATED_ERROR_PREFIX):
                found.append(f'{path.relative_to(ROOT)}:{line}: {value}')
    assert not found, 'topic names spelled outside dlc_ros/contract.py:\n' + '\n'.join(found)


@pytest.mark.parametrize('topic', contract.contract_topics(2), ids=str)
def test_every_topic_has_a_message_type_and_qos(topic):
    assert topics.message_type(topic).__name__ == topic.msg_type.split('/')[-1]
    assert topics.profile(topic.qos) is not None and topics.profile(topic.sub_qos) is not None
    assert contract.topic(topic.name) == topic


def test_topics_are_unique_and_estimated_errors_numbered_from_one():
    all_topics = contract.contract_topics(3)
    assert len(set(all_topics)) == len(all_topics)
    assert contract.estimated_error(1) == '/dlc_controller/estimated_error/l1'
    with pytest.raises(KeyError):
        contract.topic('/not/a/contract/topic')


def test_status_codes_are_unique_and_carry_a_level_and_text():
    # Equal values would silently alias two members: every name keeps its own code.
    assert len(contract.Status.__members__) == len({s.value for s in contract.Status})
    for status in contract.Status:
        assert status.level in contract.Level and status.text
    assert contract.Level.WARN == 'WARN' and contract.Level.ERROR.severity == 2
    assert contract.Status.of_step('ERROR') is contract.Status.STEP_FAILED
