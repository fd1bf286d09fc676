"""Keyframe sets shipped with a task: models/<task>/keyframes.yaml, a list of named TaskStates (paper Alg. 3).

Format: a list of mappings with keys name, joints ({joint: position}), objects ({body: [x y z qw qx qy qz]}),
extras ({name: value}). Missing values are taken from the task's own reset state, so a keyframe only says what
matters. Every keyframe is checked by actually placing it (set_state) on a fresh task instance.
"""
import pathlib
from typing import List, Tuple

from trl_sim.mujoco_task import MODELS
from trl_sim.task_api import TaskState, read_entries


def keyframes_path(scene: str) -> pathlib.Path:
    return MODELS / scene / 'keyframes.yaml'


def load_keyframes(task, path=None) -> List[Tuple[str, TaskState]]:
    path = pathlib.Path(path or keyframes_path(task.scene))
    entries = read_entries(path, 'keyframes')
    out = []
    for i, entry in enumerate(entries):
        if not isinstance(entry, dict) or not {'name'} <= set(entry) <= {'name', 'joints', 'objects', 'extras'}:
            raise ValueError(f'{path}: keyframe {i} must be a mapping with name and optional joints, objects, extras')
        task.reset(0)
        state = task.state_with(entry.get('joints', {}), entry.get('objects', {}), entry.get('extras', {}))
        try:
            task.set_state(state)
        except ValueError as exc:
            raise ValueError(f'{path}: keyframe {i} ({entry["name"]}): {exc}') from exc
        out.append((str(entry['name']), task.get_state()))
    return out
