"""trl_msgs: every interface imports, round-trips through CDR with non-default values, and is documented."""
import importlib
import pathlib
import re

import pytest
from rclpy.serialization import deserialize_message, serialize_message

from trl_tools.health import import_interface, trl_msgs_interfaces

MSGS_DIR = pathlib.Path(__file__).resolve().parents[1] / 'trl_msgs'
NAMES = trl_msgs_interfaces()

_PRIMITIVES = {
    'boolean': True, 'string': 'x', 'octet': b'\x07', 'char': 7, 'byte': b'\x07',
    'int8': -7, 'uint8': 7, 'int16': -7, 'uint16': 7, 'int32': -7, 'uint32': 7, 'int64': -7, 'uint64': 7,
    'float': 0.5, 'double': 1.5,
}


def _value(type_name):
    """A non-default value for a rosidl field type string ('double', 'sequence<string>', 'std_msgs/Header')."""
    seq = re.fullmatch(r'sequence<(.+?)(, \d+)?>', type_name)
    if seq:
        inner = seq.group(1)
        if inner in ('uint8', 'octet'):
            return bytes([1, 2, 3]) if inner == 'octet' else [1, 2, 3]
        return [_value(inner), _value(inner)]
    if type_name in _PRIMITIVES:
        return _PRIMITIVES[type_name]
    if type_name.startswith('string<'):
        return 'x'
    pkg, name = type_name.split('/')
    return _filled(getattr(importlib.import_module(pkg + '.msg'), name))


def _filled(cls):
    msg = cls()
    for field, type_name in cls.get_fields_and_field_types().items():
        setattr(msg, field, _value(type_name))
    return msg


def _message_classes(name):
    cls = import_interface(name)
    return [cls.Request, cls.Response] if name.startswith('srv/') else [cls]


def test_index_lists_every_interface_file():
    on_disk = sorted(f'{p.parent.name}/{p.stem}' for p in MSGS_DIR.glob('*/*') if p.suffix in ('.msg', '.srv'))
    assert NAMES == on_disk
    assert len(NAMES) >= 17


@pytest.mark.parametrize('name', NAMES)
def test_round_trips_through_cdr(name):
    for cls in _message_classes(name):
        default, filled = cls(), _filled(cls)
        if cls.get_fields_and_field_types():  # GetState.Request has no fields
            assert filled != default, f'{cls.__name__}: the filler set no field'
        for msg in (default, filled):
            assert deserialize_message(serialize_message(msg), cls) == msg


@pytest.mark.parametrize('name', NAMES)
def test_every_field_is_documented(name):
    """Every field line has a comment right above it (or on its own line): meaning, units, frame."""
    path = MSGS_DIR / (name + '.' + name.split('/')[0])
    lines = path.read_text().splitlines()
    for i, line in enumerate(lines):
        stripped = line.strip()
        if not stripped or stripped.startswith('#') or stripped == '---':
            continue
        j = i - 1  # walk up over sibling fields of one commented group
        while j >= 0 and lines[j].strip() and not lines[j].strip().startswith('#') and lines[j].strip() != '---':
            j -= 1
        assert ('#' in line) or (j >= 0 and lines[j].strip().startswith('#')), \
            f'{path.name}:{i + 1}: field "{stripped}" has no comment'


def test_task_state_reuses_joint_state_and_keeps_terminated_apart_from_truncated():
    from trl_msgs.msg import TaskState
    from trl_msgs.srv import Step
    assert TaskState.get_fields_and_field_types()['joints'] == 'sensor_msgs/JointState'
    fields = Step.Response.get_fields_and_field_types()
    assert fields['terminated'] == 'boolean' and fields['truncated'] == 'boolean'
    assert fields['observation'] == 'trl_msgs/Observation'


def test_sample_starts_learn_constants_are_the_cores_learnings_in_order():
    """SampleStart's LEARN_* constants and trl_learning.start_tickets.LEARNINGS say the same (the nodes translate
    one into the other by position)."""
    from trl_learning.ros.workers import learning_of
    from trl_learning.start_tickets import LEARNINGS
    from trl_msgs.srv import SampleStart
    response = SampleStart.Response
    assert [getattr(response, 'LEARN_' + name.upper()) for name in LEARNINGS] == list(range(len(LEARNINGS)))
    assert [learning_of(k) for k in range(len(LEARNINGS))] == list(LEARNINGS)
    with pytest.raises(ValueError, match='LEARN_'):
        learning_of(len(LEARNINGS))
