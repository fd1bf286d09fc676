"""TaskStates as YAML, the one format for goal states and keyframes of every task and of robot drivers.

A file is a list of entries: {name, joints: {joint: position}, velocities: {joint: velocity},
objects: {body: [x y z qw qx qy qz]}, twists: {body: [vx vy vz wx wy wz]}, extras: {name: value},
snapshot: base64 text}; every key but `name` is optional (`snapshot`: an emulator's save state,
TaskState.snapshot). Values an entry leaves out are taken from a template state (a driver's reset state, for
example), with velocities and twists zero: a key state only says what matters. A real driver's user makes one
by teleoperating the robot and saving `get_state` with `entry_from_state`.
"""
import base64
import binascii
import pathlib
from typing import Dict, List, Sequence, Tuple

import yaml

from trl_common.task_types import TaskState, read_entries

KEYS = {'name', 'joints', 'velocities', 'objects', 'twists', 'extras', 'snapshot'}


def _mapping(entry: dict, key: str, where: str) -> Dict:
    value = entry.get(key, {}) or {}
    if not isinstance(value, dict):
        raise ValueError(f'{where}: {key} must be a mapping of name -> value')
    return value


def state_from_entry(entry, template: TaskState, where: str = 'state') -> TaskState:
    """One entry -> a full TaskState shaped like `template`. ValueError naming an unknown name or bad value."""
    if not isinstance(entry, dict) or 'name' not in entry or not set(entry) <= KEYS:
        raise ValueError(f'{where}: an entry is a mapping with name and optional {sorted(KEYS - {"name"})}')
    joints, vels = _mapping(entry, 'joints', where), _mapping(entry, 'velocities', where)
    objects, twists = _mapping(entry, 'objects', where), _mapping(entry, 'twists', where)
    extras = _mapping(entry, 'extras', where)
    for given, known, what in ((joints, template.joint_names, 'joint'), (vels, template.joint_names, 'joint'),
                               (objects, template.object_names, 'object'), (twists, template.object_names, 'object'),
                               (extras, template.extra_names, 'extra')):
        unknown = [n for n in given if n not in known]
        if unknown:
            raise ValueError(f'{where}: unknown {what} {unknown}; known: {list(known)}')
    try:
        state = TaskState(
            list(template.joint_names),
            [float(joints.get(n, p)) for n, p in zip(template.joint_names, template.joint_positions)],
            [float(vels.get(n, 0.0)) for n in template.joint_names] if template.joint_names else [],
            list(template.object_names),
            [[float(v) for v in objects.get(n, p)] for n, p in zip(template.object_names, template.object_poses)],
            list(template.extra_names),
            [float(extras.get(n, v)) for n, v in zip(template.extra_names, template.extra_values)],
            [[float(v) for v in twists.get(n, [0.0] * 6)] for n in template.object_names]
            if template.object_twists or twists else [])
    except (TypeError, ValueError) as exc:
        raise ValueError(f'{where}: {exc}') from exc
    if 'snapshot' in entry:
        try:
            state.snapshot = base64.b64decode(str(entry['snapshot']), validate=True)
        except (binascii.Error, ValueError) as exc:
            raise ValueError(f'{where}: snapshot is not base64 text: {exc}') from exc
    else:
        state.snapshot = bytes(template.snapshot)
    try:
        state.check_shape()
    except ValueError as exc:
        raise ValueError(f'{where}: {exc}') from exc
    return state


def entry_from_state(name: str, state: TaskState) -> dict:
    entry = {'name': name}
    if state.joint_names:
        entry['joints'] = {n: float(v) for n, v in zip(state.joint_names, state.joint_positions)}
        if any(state.joint_velocities):
            entry['velocities'] = {n: float(v) for n, v in zip(state.joint_names, state.joint_velocities)}
    if state.object_names:
        entry['objects'] = {n: [float(v) for v in p] for n, p in zip(state.object_names, state.object_poses)}
        if any(any(t) for t in state.object_twists):
            entry['twists'] = {n: [float(v) for v in t] for n, t in zip(state.object_names, state.object_twists)}
    if state.extra_names:
        entry['extras'] = {n: float(v) for n, v in zip(state.extra_names, state.extra_values)}
    if state.snapshot:
        entry['snapshot'] = base64.b64encode(bytes(state.snapshot)).decode('ascii')
    return entry


def load_states(path, template: TaskState, what: str = 'states') -> List[Tuple[str, TaskState]]:
    path = pathlib.Path(path)
    return [(str(e.get('name')) if isinstance(e, dict) else str(i),
             state_from_entry(e, template, f'{path}: {what} {i}'))
            for i, e in enumerate(read_entries(path, what))]


def save_states(path, named_states: Sequence[Tuple[str, TaskState]], comment: str = '') -> pathlib.Path:
    """Write atomically (temp file + rename): a crash never leaves half a file."""
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = ''.join(f'# {line}\n' for line in comment.splitlines())
    text += yaml.safe_dump([entry_from_state(n, s) for n, s in named_states], sort_keys=False)
    tmp = path.with_name(path.name + '.tmp')
    tmp.write_text(text)
    tmp.replace(path)
    return path
