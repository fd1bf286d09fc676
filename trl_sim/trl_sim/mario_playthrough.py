"""A play-through of a Mario level by search over emulator snapshots: where the shipped goal state and keyframes
of `mario` come from (scripts/make_mario_states.py writes them to models/mario/states_<level>.yaml).

The search (ours; the paper gives its keyframes no source): from the furthest snapshot that is safe, try a chunk
of 12 random actions biased to the right (J .10, R .35, L .05, JR .45, JL .05); keep where it ends if Mario got
further, is alive, and is still alive after 10 more steps walking right (a jump into a pit kills only later).
After every 2,000 chunks without a new safe point it backs off two safe points. Seeded, so a run is repeatable
on one emulator build. Measured here: 1-1 to the flagpole in ~45 s and ~2,800 env steps.
"""
import time
from typing import List, Tuple

import numpy as np

from trl_sim.mario import FLAG_X, TILE, Mario
from trl_sim.task_api import TaskState

CHUNK, PROBE, BACK_OFF_EVERY = 12, 10, 2000
BIAS = (0.10, 0.35, 0.05, 0.45, 0.05)  # J, R, L, JR, JL
RIGHT = 1


def play_through(task: Mario, seed: int = 0, time_limit_s: float = 600.0) -> List[TaskState]:
    """The safe points of one run from the level's start to the flagpole, in order (each a get_state, steps
    0); RuntimeError when the flagpole is not reached within `time_limit_s`."""
    rng = np.random.default_rng(seed)
    task.reset()
    trail, tries, t0 = [task.get_state()], 0, time.monotonic()
    while time.monotonic() - t0 < time_limit_s:
        task.set_state(trail[-1])
        for a in rng.choice(len(BIAS), size=CHUNK, p=BIAS):
            result = task.step(int(a))
            if result.terminated or result.truncated:
                break
        tries += 1
        if result.terminated and result.reward > 0:
            return trail
        if not result.terminated and task.x_pixels() > trail[-1].extra_values[0] * TILE and _safe(task):
            task.steps = 0
            trail.append(task.get_state())
        elif tries % BACK_OFF_EVERY == 0 and len(trail) > 3:
            del trail[-2:]
    raise RuntimeError(f'mario {task.level}: the search did not reach the flagpole in {time_limit_s:.0f} s '
                       f'(furthest x = {trail[-1].extra_values[0]:.1f} tiles)')


def _safe(task: Mario) -> bool:
    here = task.get_state()
    alive = True
    for _ in range(PROBE):
        if task.step(RIGHT).terminated:
            alive = task.at_flag()
            break
    task.set_state(here)
    return alive


def goal_and_keyframes(task: Mario, trail: List[TaskState], keyframes: int = 4,
                       goal_tiles_before_flag: float = 3.0) -> List[Tuple[str, TaskState]]:
    """The states file of a level: 'goal', the last safe point on the ground at least `goal_tiles_before_flag`
    tiles before the flagpole from which hopping right reaches it (the flagpole itself is a cut-scene: no walk
    starts there), and `keyframes` at k / (keyframes + 1) of the level's length: where Mario lands walking right
    from the first safe point at or past it (the next one if he dies)."""
    flag = FLAG_X[task.level] / TILE
    goal = None
    for state in reversed(trail):
        if state.extra_values[0] <= flag - goal_tiles_before_flag and _grounded(task, state) \
                and _hops_to_flag(task, state):
            goal = state
            break
    if goal is None:
        raise RuntimeError(f'mario {task.level}: no safe point on the ground of the play-through hops to the '
                           'flagpole')
    start = trail[0].extra_values[0]
    out = [('goal', goal)]
    for k in range(1, keyframes + 1):
        target = start + k * (flag - start) / (keyframes + 1)
        landed = (_landed(task, s) for s in trail if s.extra_values[0] >= target)
        state = next((s for s in landed if s is not None), None)
        if state is None:
            raise RuntimeError(f'mario {task.level}: no safe point past {target:.1f} tiles lands alive')
        out.append((f'{k}/{keyframes + 1} of the level', state))
    return out


def _landed(task: Mario, state: TaskState, budget: int = 30):
    """Where Mario first stands on the ground walking right from `state` (steps 0), or None if he dies first."""
    task.set_state(state)
    for _ in range(budget):
        if _grounded(task, None):
            task.steps = 0
            return task.get_state()
        if task.step(RIGHT).terminated:
            return None
    return None


def _grounded(task: Mario, state) -> bool:
    """Standing on the ground, on the screen (a start state whose view shows Mario, not one mid-jump); `state`
    None: as the task is now."""
    from trl_sim.mario import RAM_FLOAT_STATE, RAM_Y_VIEWPORT
    if state is not None:
        task.set_state(state)
    return task.nes[RAM_FLOAT_STATE] == 0 and task.nes[RAM_Y_VIEWPORT] == 1


# Hopping right: JR held 6 steps (a full jump), then R 2 steps (A released, so that the next J jumps again).
HOP = (3,) * 6 + (RIGHT,) * 2


def _hops_to_flag(task: Mario, state: TaskState, budget: int = 80) -> bool:
    """From `state`, hopping right reaches the flagpole (whose base is a block: walking stops at it)."""
    task.set_state(state)
    for i in range(budget):
        result = task.step(HOP[i % len(HOP)])
        if result.terminated:
            return result.reward > 0
    return False
