"""E MuJoCo tasks of one kind stepped together, their camera views drawn at once (trl_sim.batch_render), and a
lane view per task for a learner that steps E environments (trl_learning.a3c.BatchedWorker).

    batch = TaskBatch([make_task('grasp', seed=i) for i in range(8)])
    steps = batch.step_all([a0, None, a2, ...])   # None: that task is not stepped this round
    env = batch.lanes[3]                          # reset_to / reset / set_state / get_state / step, and
    env.step_async(a); ...; env.step_wait()       # step_async for several lanes, then step_wait for each

A lane's step_async only records the action. The first step_wait after a round of step_asyncs steps every lane
that has one (in lane order), draws their views in one go, and hands each lane its Step; the others' step_wait
then return theirs. A lane with no step_async in a round (its episode ended) is not stepped. An error in one
lane's step (a refused action, a MuJoCo warning) is raised by that lane's step_wait; the other lanes' steps stand.

Observations are those of each task's own observe(), bit for bit, in the default mode; `one_read=True` reads
all views back in one call from one framebuffer (faster, within a rounding step: see batch_render).
The pure core: no rclpy.
"""
import time
from typing import Dict, List, Optional, Sequence

import numpy as np

from trl_sim.batch_render import BatchRenderer
from trl_sim.task_api import Step, TaskState


class TaskBatch:
    def __init__(self, tasks: Sequence, one_read: bool = False):
        self.tasks = list(tasks)
        self.renderer = BatchRenderer(self.tasks, one_read)
        for t in self.tasks:
            t.render_observations = False  # this batch draws their views
        self.lanes = [TaskLane(self, i) for i in range(len(self.tasks))]
        self._pending: Dict[int, int] = {}
        self._done: Dict[int, object] = {}  # lane -> Step or the exception its step raised
        self.sim_s = self.render_s = 0.0
        self.steps = self.frames = self.render_calls = 0

    def __len__(self) -> int:
        return len(self.tasks)

    def step_all(self, actions: Sequence[Optional[int]]) -> List[Optional[Step]]:
        """Step tasks[i] with actions[i] (None: not stepped, its entry None), draw the stepped views at once.
        The first error a step raised is raised after all the others have stepped."""
        if len(actions) != len(self.tasks):
            raise ValueError(f'step_all: {len(actions)} actions for {len(self.tasks)} tasks')
        if self._pending or self._done:
            raise RuntimeError('step_all: lanes have steps in flight (step_async without step_wait)')
        results = self._run({i: a for i, a in enumerate(actions) if a is not None})
        errors = [r for r in results.values() if isinstance(r, BaseException)]
        if errors:
            raise errors[0]
        return [results.get(i) for i in range(len(self.tasks))]

    def _run(self, actions: Dict[int, int]) -> Dict[int, object]:
        out: Dict[int, object] = {}
        t0 = time.perf_counter()
        for i in sorted(actions):
            try:
                out[i] = self.tasks[i].step(actions[i])
            except Exception as e:  # noqa: B902 (handed to the lane that asked for this step)
                out[i] = e
        t1 = time.perf_counter()
        ok = [i for i in sorted(out) if isinstance(out[i], Step)]
        for i, obs in zip(ok, self.renderer.render(ok)):
            out[i].observation = obs
        t2 = time.perf_counter()
        self.sim_s += t1 - t0
        self.render_s += t2 - t1
        self.steps += len(actions)
        self.frames += len(ok)
        self.render_calls += 1 if ok else 0
        return out

    def _flush(self) -> None:
        pending, self._pending = self._pending, {}
        self._done.update(self._run(pending))

    def observe(self, i: int) -> np.ndarray:
        return self.renderer.render([i])[0]

    def profile_summary(self) -> str:
        """Where the batch's step time went: simulation (physics, IK, outcome) and drawing the views."""
        if not self.steps:
            return 'task batch: no steps yet'
        total = self.sim_s + self.render_s
        return (f'task batch ({len(self.tasks)} x {self.tasks[0].name}): {self.steps} steps, '
                f'sim {1e6 * self.sim_s / self.steps:.0f} us/step ({100 * self.sim_s / total:.0f}%), '
                f'render {1e6 * self.render_s / max(1, self.frames):.0f} us/frame '
                f'({100 * self.render_s / total:.0f}%, {self.frames / max(1, self.render_calls):.1f} frames/call), '
                f'{self.steps / total:.0f} steps/s')

    def close(self) -> None:
        for t in self.tasks:
            t.render_observations = True
        self.renderer.close()


class TaskLane:
    """One task of a TaskBatch, as an environment: step_async / step_wait (SB3 VecEnv's names) for the
    batched path, step for one at a time, and the task's reset_to / reset / set_state / get_state. Any other
    attribute (action_spec, observation_spec, name, spec(), ...) is the task's."""

    def __init__(self, batch: TaskBatch, index: int):
        self.batch, self.index = batch, index

    @property
    def task(self):
        return self.batch.tasks[self.index]

    def __getattr__(self, name):
        if name in ('batch', 'index'):
            raise AttributeError(name)
        return getattr(self.task, name)

    def _idle(self, what: str) -> None:
        if self.index in self.batch._pending or self.index in self.batch._done:
            raise RuntimeError(f'lane {self.index}: {what} while its step is in flight (step_wait first)')

    def step_async(self, action: int) -> None:
        self._idle('step_async')
        self.batch._pending[self.index] = action

    def step_wait(self) -> Step:
        b = self.batch
        if self.index not in b._done:
            if self.index not in b._pending:
                raise RuntimeError(f'lane {self.index}: step_wait without step_async')
            b._flush()
        result = b._done.pop(self.index)
        if isinstance(result, BaseException):
            raise result
        return result

    def step(self, action: int) -> Step:
        self.step_async(action)
        return self.step_wait()

    def observe(self) -> np.ndarray:
        return self.batch.observe(self.index)

    def set_state(self, state: TaskState) -> np.ndarray:
        self._idle('set_state')
        self.task.set_state(state)
        return self.observe()

    def reset(self, seed: Optional[int] = None) -> np.ndarray:
        self._idle('reset')
        self.task.reset(seed)
        return self.observe()

    def reset_to(self, start: Optional[TaskState]) -> np.ndarray:
        return self.reset() if start is None else self.set_state(start)

    def get_state(self) -> TaskState:
        return self.task.get_state()
