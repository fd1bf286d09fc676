"""The curriculum's environment (curriculum_api.CurriculumEnv) over the calls a robot driver offers.

The curriculum needs nothing but set_state / step / get_state / reset (trl_msgs services of sim_node, or of a
real driver) to make its random walks (paper Alg. 2) and nearby sets (Alg. 1, 3), plus a known goal state
(Assumption 2, from a YAML file). `TaskDriver` adapts an in-process trl_sim task; curriculum_node adapts the
ROS services the same way.

Episode counters (our choice, documented in the driver contract): task extras such as 'steps' count time within
an episode; the driver names them in its task spec (TaskSpec.episode_counters). A start state must begin a fresh
episode, so every state the curriculum makes has them set to 0, and they are left out of the state vector the
kernel compares (two visits of one cell are the same state).
"""
from typing import List, Protocol, Sequence

import numpy as np

from trl_common.task_types import TaskState


class StateDriver(Protocol):
    num_actions: int

    def reset(self) -> TaskState:
        """A fresh episode at the task start; returns its state."""

    def set_state(self, state: TaskState) -> None:
        """Place the task in `state` (ValueError when refused)."""

    def step(self, action: int) -> bool:
        """One action; returns True when the episode ended in a terminal state."""

    def get_state(self) -> TaskState: ...


class TaskDriver:
    """A trl_sim Task as a StateDriver (in-process tests, benchmarks)."""

    def __init__(self, task):
        self.task = task
        self.num_actions = task.action_spec.num_actions

    def reset(self) -> TaskState:
        self.task.reset()
        return self.task.get_state()

    def set_state(self, state: TaskState) -> None:
        self.task.set_state(state)

    def step(self, action: int) -> bool:
        return bool(self.task.step(action).terminated)

    def get_state(self) -> TaskState:
        return self.task.get_state()


# How RandomWalk (Alg. 2) draws its actions. 'uniform' is the paper's "randomly take x_i steps"; 'self_avoiding'
# (our option) draws each action uniformly among those that reach a state the walk has not visited yet.
WALK_RULES = ('uniform', 'self_avoiding')


class DriverCurriculumEnv:
    def __init__(self, driver: StateDriver, goal: TaskState, episode_counters: Sequence[str] = ('steps',),
                 task_start_samples: int = 1, nearby_steps: int = 2, walk_rule: str = 'uniform'):
        if walk_rule not in WALK_RULES:
            raise ValueError(f'walk_rule = {walk_rule!r}: one of {", ".join(WALK_RULES)}')
        self.walk_rule = walk_rule
        if task_start_samples < 1:
            raise ValueError(f'task_start_samples = {task_start_samples}: must be >= 1')
        if nearby_steps < 1:
            raise ValueError(f'nearby_steps = {nearby_steps}: must be >= 1')
        self.driver, self.counters = driver, tuple(episode_counters)
        self.nearby_steps = nearby_steps
        goal.check_shape()
        self.goal = self.fresh(goal)
        self.driver.set_state(self.goal)  # a goal the driver refuses is an error now, not in phase 1
        # P_task: the task start, sampled `task_start_samples` times (tasks with random starts have many)
        self.task_starts = [self.fresh(self.driver.reset()) for _ in range(task_start_samples)]
        missing = [n for n in self.counters if n not in self.task_starts[0].extra_names]
        if missing:  # a counter of another name would never be zeroed: starts that never match the task start
            raise ValueError(f'episode_counters {missing}: not among the extras of the driver\'s states '
                             f'{list(self.task_starts[0].extra_names)}')
        if len(self.state_vector(self.goal)) != len(self.state_vector(self.task_starts[0])):
            raise ValueError(f'goal state has {len(self.state_vector(self.goal))} values, the driver\'s states '
                             f'{len(self.state_vector(self.task_starts[0]))}: a goal of another task?')

    def fresh(self, state: TaskState) -> TaskState:
        """The same state at the start of an episode: episode counters set to 0."""
        values = [0.0 if n in self.counters else float(v) for n, v in zip(state.extra_names, state.extra_values)]
        return TaskState(list(state.joint_names), list(state.joint_positions), list(state.joint_velocities),
                         list(state.object_names), [list(p) for p in state.object_poses], list(state.extra_names),
                         values, [list(t) for t in state.object_twists], bytes(state.snapshot))

    def goal_state(self) -> TaskState:
        return self.goal

    def start_like(self, state: TaskState, template: TaskState, what: str) -> TaskState:
        """`state` as a start state (fresh), after checking it has the shape and the names of `template` (the
        driver's reset state): a keyframe from outside is refused here, naming what differs, not mid-run."""
        try:
            state.check_shape()
        except ValueError as exc:
            raise ValueError(f'{what}: {exc}') from exc
        for field, mine, theirs in (('joints', state.joint_names, template.joint_names),
                                    ('objects', state.object_names, template.object_names),
                                    ('extras', state.extra_names, template.extra_names)):
            if list(mine) != list(theirs):
                raise ValueError(f"{what}: {field} {list(mine)}, the driver's states have {list(theirs)}")
        return self.fresh(state)

    def task_start_states(self) -> List[TaskState]:
        return list(self.task_starts)

    def random_walk(self, state: TaskState, steps: int, rng: np.random.Generator) -> TaskState:
        """RandomWalk of Alg. 2: `steps` uniformly random actions from `state`, the state reached as a fresh start.

        A walk that ends in a terminal state (the goal, a fall, a death) returns the state just before that
        step (our choice; Alg. 2 is silent): a terminal state begins no episode, so it is no start state, and
        from near the goal a walk that steps onto it would hand Alg. 2 a candidate every rollout of which
        'succeeds' in 0 steps. So the walk reads the state before every step but the first (one get_state a
        step; a replay of the actions would be cheaper but assumes a deterministic driver, which a robot is not).
        A terminal first step returns `state` itself. That is walk_rule 'uniform'; under 'self_avoiding' the
        actions are drawn as _self_avoiding_walk says, and a step that would end the episode is undone instead.
        """
        if self.walk_rule == 'self_avoiding':
            return self._self_avoiding_walk(state, steps, rng)
        self.driver.set_state(state)
        before = state
        for i in range(steps):
            if i:
                before = self.driver.get_state()
            if self.driver.step(int(rng.integers(self.driver.num_actions))):
                return self.fresh(before)
        return self.fresh(self.driver.get_state())

    def _self_avoiding_walk(self, state: TaskState, steps: int, rng: np.random.Generator) -> TaskState:
        """walk_rule 'self_avoiding': each step is a uniformly random action among those that reach a state this
        walk has not visited (the actions are tried in a random order, each try that lands on a visited state or
        ends the episode is undone with set_state). When every action revisits (a dead end), one uniformly random
        action among those that do not end the episode is taken (at a corridor's dead end that may be a bump into
        a wall, staying put), and the walk goes on from there; when every action ends the episode, the walk stops
        where it is. Undoing sets the state before the try with its episode counters at 0, so a walk longer than
        the task's step limit is still undone into a state the driver takes.

        Why: in a maze's corridors a uniform walk is as likely to end nearer the goal as farther; on maze40, walks
        of 320 steps from 34 steps out end +1.1 steps farther from the exit on average, self-avoiding ones +67
        (bench/bench_walk_reach.py). "Visited" is equality of state_vector (counters left out), rounded to 9
        decimals (a value read back from a driver, or -0.0, matches the one from a state file). On continuous
        states, which never repeat exactly, the rule only differs from 'uniform' in that a step that would end
        the episode is undone and the walk goes on. A state's snapshot is not compared: for a task whose
        snapshot carries what the named values do not (Mario's emulator), a step that leaves those values as
        they were counts as a revisit. It costs up to num_actions tries (step, get_state, and a set_state to
        undo) per step, and one more step and get_state at a dead end."""
        before = self.fresh(state)
        self.driver.set_state(before)
        visited = {self._visit_key(before)}
        for _ in range(steps):
            revisits = []
            for action in rng.permutation(self.driver.num_actions):
                ended = self.driver.step(int(action))
                now = None if ended else self.driver.get_state()
                if now is not None and self._visit_key(now) not in visited:
                    break
                if now is not None:
                    revisits.append(int(action))
                self.driver.set_state(before)  # undo the try; the driver stands at `before` again
            else:
                if not revisits:
                    return self.fresh(before)  # every action ends the episode: stop here
                if self.driver.step(revisits[int(rng.integers(len(revisits)))]):
                    self.driver.set_state(before)  # a driver that is not deterministic ended it this time
                    return self.fresh(before)
                now = self.driver.get_state()
            before = self.fresh(now)
            visited.add(self._visit_key(before))
        return self.fresh(before)

    def _visit_key(self, state: TaskState) -> bytes:
        return (np.round(np.asarray(self.state_vector(state), dtype=np.float64), 9) + 0.0).tobytes()

    def sample_nearby(self, state: TaskState, count: int, rng: np.random.Generator) -> List[TaskState]:
        return [self.random_walk(state, self.nearby_steps, rng) for _ in range(count)]

    def vector_names(self, state: TaskState) -> List[str]:
        """A name for every value of state_vector(state), in its order (CSV headers, plot axes)."""
        names = [f'{j}.position' for j in state.joint_names] + [f'{j}.velocity' for j in state.joint_names
                                                                if state.joint_velocities]
        names += [f'{o}.{c}' for o in state.object_names for c in ('x', 'y', 'z', 'qw', 'qx', 'qy', 'qz')]
        names += [f'{o}.{c}' for o in state.object_names if state.object_twists
                  for c in ('vx', 'vy', 'vz', 'wx', 'wy', 'wz')]
        return names + [n for n in state.extra_names if n not in self.counters]

    def state_vector(self, state: TaskState) -> np.ndarray:
        kept = [(n, v) for n, v in zip(state.extra_names, state.extra_values) if n not in self.counters]
        return TaskState(state.joint_names, state.joint_positions, state.joint_velocities, state.object_names,
                         state.object_poses, [n for n, _ in kept], [v for _, v in kept],
                         state.object_twists).vector()
