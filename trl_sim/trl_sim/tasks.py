"""The task registry (in the spirit of gymnasium.register): one entry per task says how to make it, its goal
state and its shipped keyframes. A task's other facts (action count, observation shape and encodings, step
limit) come from the task object itself (`Task.spec()`), which sim_node publishes on ~/task_spec for the
learner. Adding a task: its module, its model folder, and one `register(...)` line below (docs/add_a_task.md).

Entries name their code as 'module:attribute' strings, imported on use, so MuJoCo is imported only for the
MuJoCo tasks. `mazeN` is an N x N maze (shipped layout for 40 and 100, generated from the seed otherwise);
`mario` is Super Mario Bros. 1-1, `marioW-S` another level (mario1-2).
"""
import dataclasses
import importlib
import re
from typing import Callable, Dict, List, Optional, Tuple

from trl_sim.task_api import Task, TaskState


@dataclasses.dataclass(frozen=True)
class TaskEntry:
    name: str          # the task name; 'maze' stands for every mazeN
    make: str          # 'module:callable(seed, max_steps) -> Task' (max_steps None: the task's own)
    goal: str          # 'module:callable(task) -> TaskState' (paper Assumption 2: a known goal state)
    keyframes: str     # 'module:callable(task) -> [(name, TaskState)]' shipped keyframes; '' for none
    summary: str       # one line for `trl train --help` and errors
    listed: str = ''   # how lists of known tasks show it (default: its name)


REGISTRY: Dict[str, TaskEntry] = {}


def register(entry: TaskEntry) -> None:
    if entry.name in REGISTRY:
        raise ValueError(f"task '{entry.name}' is registered twice")
    REGISTRY[entry.name] = entry


def _resolve(ref: str) -> Callable:
    module, _, attr = ref.partition(':')
    return getattr(importlib.import_module(module), attr)


def known() -> List[str]:
    return [e.listed or e.name for e in REGISTRY.values()]


def entry_for(name: str) -> Tuple[TaskEntry, dict]:
    """The registry entry of task `name` and the arguments its name carries (a maze's size)."""
    match = re.fullmatch(r'maze(\d+)', name or '')
    if match:
        size = int(match.group(1))
        if size < 3:
            raise ValueError(f"task '{name}': a maze needs N >= 3")
        return REGISTRY['maze'], {'size': size}
    match = re.fullmatch(r'mario(\d-\d)?', name or '')
    if match:
        return REGISTRY['mario'], {'level': match.group(1) or '1-1'}
    if name in REGISTRY and name not in ('maze', 'mario'):
        return REGISTRY[name], {}
    raise ValueError(f"unknown task '{name}'; known tasks: {', '.join(known())}")


def make_task(name: str, seed: Optional[int] = None, max_steps: Optional[int] = None) -> Task:
    entry, args = entry_for(name)
    return _resolve(entry.make)(seed=seed, max_steps=max_steps, **args)


def goal_of(task: Task) -> TaskState:
    entry, _ = entry_for(task.name)
    return _resolve(entry.goal)(task)


def shipped_keyframes(task: Task) -> List[Tuple[str, TaskState]]:
    entry, _ = entry_for(task.name)
    if not entry.keyframes:
        raise ValueError(f"task '{task.name}' ships no keyframes")
    return _resolve(entry.keyframes)(task)


register(TaskEntry('maze', 'trl_sim.maze:make_maze', 'trl_sim.goals:maze_goal', 'trl_sim.maze:load_keyframes',
                   'N x N maze seen through a 9 x 9 egocentric window (paper App. C)',
                   listed='maze7, maze40, maze100, mazeN (any N >= 3)'))
register(TaskEntry('grasp', 'trl_sim.grasp:make', 'trl_sim.goals:scripted_goal',
                   'trl_sim.keyframe_files:load_keyframes', 'arm grasps a cube, depth camera (App. C)'))
register(TaskEntry('conveyance', 'trl_sim.conveyance:make', 'trl_sim.goals:scripted_goal',
                   'trl_sim.keyframe_files:load_keyframes', 'arm carries a ball to the green basket (App. C)'))
register(TaskEntry('pick_and_place', 'trl_sim.pick_and_place:make', 'trl_sim.goals:scripted_goal',
                   'trl_sim.keyframe_files:load_keyframes', 'arm stacks plates with a magnet (App. C)'))
register(TaskEntry('mario', 'trl_sim.mario:make', 'trl_sim.mario:shipped_goal', 'trl_sim.mario:shipped_keyframes',
                   'Super Mario Bros. 1-1 through a 16 x 13 tile view (paper App. C.2)',
                   listed='mario (1-1), marioW-S (another level: mario1-2)'))
