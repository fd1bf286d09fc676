"""The pure environment API every trl_sim task implements (no rclpy): the Task base class and the helpers the
tasks share. The data types it speaks (TaskState, Step, the specs) live in trl_common.task_types, shared with the
learner and any robot driver; they are re-exported here for the tasks.
"""
import abc
from typing import List, Optional, Sequence, Tuple

import numpy as np

from trl_common.task_types import (ECHO_LIMIT, ActionSpec, ObservationSpec, Step, TaskSpec,  # noqa: F401
                                   TaskState, quote, read_entries)


class Task(abc.ABC):
    """One environment instance. `set_state` either applies the whole state or raises and changes nothing."""

    name: str
    observation_spec: ObservationSpec
    action_spec: ActionSpec
    max_steps: int
    observation_encoding: str  # how the learner encodes a frame: maze_codes | mono8 | rgb8 | depth
    # every task here counts its episode's steps in the extra 'steps' (Maze and MuJoCo tasks alike)
    episode_counters: Tuple[str, ...] = ('steps',)
    # simulated seconds per step, by which the sim node's /clock advances: MuJoCo tasks compute it (timestep x
    # substeps); a Maze has no physics, and 0.1 s (a 10 Hz control loop) is our choice
    control_period_s: float = 0.1

    def spec(self) -> TaskSpec:
        """This task's facts, as the sim node latches them for the learner, on its task spec topic."""
        return TaskSpec(self.name, self.action_spec.num_actions, tuple(self.action_spec.names),
                        tuple(int(v) for v in self.observation_spec.shape), self.observation_spec.encoding,
                        self.observation_encoding, int(self.max_steps),
                        tuple(self.episode_counters)).check()

    @abc.abstractmethod
    def reset(self, seed: Optional[int] = None) -> np.ndarray: ...

    @abc.abstractmethod
    def step(self, action: int) -> Step: ...

    @abc.abstractmethod
    def get_state(self) -> TaskState: ...

    @abc.abstractmethod
    def set_state(self, state: TaskState) -> np.ndarray: ...

    @abc.abstractmethod
    def observe(self) -> np.ndarray: ...

    def reset_to(self, start: Optional[TaskState]) -> np.ndarray:
        """Start an episode at `start`, or at the task start when None (the learner's entry point)."""
        return self.reset() if start is None else self.set_state(start)

    def random_walk(self, state: TaskState, steps: int, rng: np.random.Generator) -> TaskState:
        """Reset to `state`, take `steps` uniformly random actions, return the state reached: the curriculum's
        RandomWalk (paper Alg. 2), by the rule of trl_learning.driver_env.DriverCurriculumEnv.random_walk. A
        walk that steps into a terminal state returns the state before that step (a terminal state is no start
        state); one that reaches the step limit stops there, so that its state is one set_state takes back."""
        self.set_state(state)
        before = self.get_state()
        for _ in range(steps):
            result = self.step(int(rng.integers(self.action_spec.num_actions)))
            if result.terminated:
                return before
            before = self.get_state()
            if result.truncated:
                break
        return before

    def sample_nearby(self, state: TaskState, count: int, rng: np.random.Generator,
                      steps: int = 2) -> List[TaskState]:
        """SampleNearby(s, K): `count` short random walks from `state` (paper Alg. 1 and 3)."""
        return [self.random_walk(state, steps, rng) for _ in range(count)]


def run_policy(task: Task, policy, budget: int) -> List[Step]:
    """Step `task` with `policy(task) -> action` until the episode ends or `budget` steps (scripted solvers)."""
    results = []
    for _ in range(budget):
        results.append(task.step(policy(task)))
        if results[-1].terminated or results[-1].truncated:
            break
    return results


def check_seed(seed) -> Optional[int]:
    if seed is None:
        return None
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f'seed {seed!r}: must be a non-negative integer')
    return int(seed)


def require_names(given: Sequence[str], known: Sequence[str], what: str) -> None:
    """Every name in `given` (a state's `<what>_names`) a string, none twice, none unknown; or ValueError."""
    field = f'{what}_names'
    odd = [n for n in given if not isinstance(n, str)]
    if odd:
        raise ValueError(f'state: {field} holds non-strings {quote(odd)}')
    seen, twice = set(), {}
    for n in given:
        if n in seen:
            twice[n] = True
        seen.add(n)
    if twice:
        raise ValueError(f'state: {field}: {what} {quote(list(twice))} given more than once')
    unknown = [n for n in given if n not in known]
    if unknown:
        raise ValueError(f'state: unknown {what} {quote(unknown)} in {field}; this task has {list(known)}')
