"""Task-start success during training (no rclpy): the y-axis of every learning curve, as in the paper's figures.

The training statistics (metrics.csv, the "last 50 episodes") count episodes from wherever the curriculum put
the robot, so they mix easy starts near the goal with hard ones. This module measures the policy from the task
start only: every `every_steps` env steps, `episodes` episodes with nothing learned, and appends a row to
task_start_eval.csv.

Who evaluates: worker 0 of A3C.train, in its own process, on its own environment, with the weights it has just
pulled: when the shared step count has passed the next mark and its episode has just ended (so no training
episode is cut short, and a driver never serves two callers). A worker with E lanes (a3c.envs_per_worker) first
lets each lane's episode end, then runs the episodes on its E environments side by side
(trl_learning.lane_eval). The other workers train on meanwhile; the point's env_steps is the count when the
evaluation began, its policy the one pulled then.

Our choice (the paper does not say how its curves were measured): actions are sampled from the policy, as in
training, not taken greedily; the curve is the success rate of the stochastic policy the workers train.
"""
import csv
import dataclasses
import os
import pathlib
import time
from typing import Callable, List, Optional

import numpy as np

from trl_learning.checkpoint import drop_torn_last_line, no_space_error

CURVE_FILE = 'task_start_eval.csv'
CURVE_FIELDS = ['wall_time', 'env_steps', 'episodes', 'successes', 'success_rate', 'mean_steps', 'mean_progress']


class EpisodePolicy:
    """What evaluate_policy drives: begin() at every episode's start, act(observation) -> action index."""

    def begin(self) -> None:
        raise NotImplementedError

    def act(self, observation) -> int:
        raise NotImplementedError


def evaluate_policy(env, policy: EpisodePolicy, episodes: int,
                    should_stop: Optional[Callable[[], bool]] = None,
                    progress: Optional[Callable[[], Optional[float]]] = None) -> dict:
    """Run `episodes` episodes from the task start (`env.reset_to(None)`, then `env.step(action)` until
    terminated or truncated); nothing is learned. Success = terminated with a positive task return (the
    workers' rule). Returns episodes (run; fewer when should_stop() said so), successes, success_rate,
    mean_steps, and mean_progress: the mean of `progress()` asked at each episode's end (how far through the
    task it got, in [0, 1]; NaN without it, or when it answers None). A successful episode counts 1: the task
    is done, wherever the progress extra ended (Mario 1-2's x starts again in the flagpole's area)."""
    if episodes < 1:
        raise ValueError(f'evaluate_policy: episodes = {episodes}: must be >= 1')
    run = successes = steps = 0
    got = []
    for _ in range(episodes):
        if should_stop is not None and should_stop():
            break
        obs = env.reset_to(None)
        policy.begin()
        task_return, n = 0.0, 0
        while True:
            step = env.step(policy.act(obs))
            obs, n = step.observation, n + 1
            task_return += float(step.reward_terms.get('task', step.reward))
            if step.terminated or step.truncated:
                break
        run += 1
        successes += int(step.terminated and task_return > 0)
        steps += n
        value = progress() if progress is not None else None
        if value is not None:
            got.append(1.0 if step.terminated and task_return > 0 else float(value))
    return {'episodes': run, 'successes': successes, 'success_rate': successes / max(1, run),
            'mean_steps': steps / max(1, run), 'mean_progress': float(np.mean(got)) if got else float('nan')}


@dataclasses.dataclass
class CurvePoint:
    wall_time: float
    env_steps: int
    episodes: int
    successes: int
    success_rate: float
    mean_steps: float
    mean_progress: float = float('nan')  # NaN: no progress measure (PolicyNodeConfig.progress_extra)


def read_curve(path) -> List[CurvePoint]:
    """The rows of a task_start_eval.csv (a half-written last row is skipped); [] when there is no file."""
    points = []
    try:
        with open(path, newline='') as f:
            for row in csv.DictReader(f):
                try:
                    points.append(CurvePoint(float(row['wall_time']), int(row['env_steps']), int(row['episodes']),
                                             int(row['successes']), float(row['success_rate']),
                                             float(row['mean_steps']), float(row.get('mean_progress') or 'nan')))
                except (KeyError, TypeError, ValueError):
                    continue
    except FileNotFoundError:
        return []
    return points


def steps_to_reach(points: List[CurvePoint], threshold: float) -> Optional[int]:
    """Env steps of the first evaluation at or above `threshold`; None when none reached it."""
    return next((p.env_steps for p in points if p.success_rate >= threshold), None)


class TaskStartCurve:
    """Task-start evaluations at every multiple of `every_steps` env steps (every_steps 0: off), appended to
    `path` (task_start_eval.csv; one row each, flushed, so a crash loses at most that row; a resumed run goes on
    after its last row). A3C.train's worker 0 runs them (`next_mark` says when) and `add` records each."""

    def __init__(self, path: Optional[pathlib.Path], every_steps: int, episodes: int):
        if every_steps < 0:
            raise ValueError(f'eval_every_steps = {every_steps}: must be >= 0 (0 = off)')
        if every_steps and episodes < 1:
            raise ValueError(f'eval_episodes = {episodes}: must be >= 1')
        self.path, self.every_steps, self.episodes = path, every_steps, episodes
        if path is not None and path.exists():
            drop_torn_last_line(path)  # a row cut short by a crash: dropped, not glued to the next
        self.points = read_curve(path) if path is not None else []
        self.on_point = None  # called with each new point, in the process that adds it (TensorBoard's log)

    @property
    def on(self) -> bool:
        return self.every_steps > 0

    def mark_after(self, env_steps: int) -> int:
        """The first multiple of every_steps above `env_steps`: when the next evaluation is due."""
        return (env_steps // self.every_steps + 1) * self.every_steps

    @property
    def next_mark(self) -> int:
        """Env steps at which the next evaluation is due (after the last recorded one)."""
        return self.mark_after(self.points[-1].env_steps if self.points else 0)

    def add(self, env_steps: int, result: dict) -> CurvePoint:
        """Record one evaluation (evaluate_policy's dict) made at `env_steps`."""
        point = CurvePoint(time.time(), int(env_steps), int(result['episodes']), int(result['successes']),
                           float(result['success_rate']), float(result['mean_steps']),
                           float(result.get('mean_progress', float('nan'))))
        self.points.append(point)
        if self.path is not None:
            try:
                self._append(point)
            except OSError as exc:
                raise no_space_error(exc, self.path) or exc
        if self.on_point is not None:
            self.on_point(point)
        return point

    def _append(self, p: CurvePoint) -> None:
        new = not self.path.exists() or self.path.stat().st_size == 0
        # a resumed run's file from before mean_progress keeps its own columns, so every row fits its header
        fields = CURVE_FIELDS if new else self.path.read_text().split('\n', 1)[0].strip().split(',')
        values = {'wall_time': f'{p.wall_time:.3f}', 'env_steps': p.env_steps, 'episodes': p.episodes,
                  'successes': p.successes, 'success_rate': f'{p.success_rate:.4f}',
                  'mean_steps': f'{p.mean_steps:.2f}',
                  'mean_progress': '' if np.isnan(p.mean_progress) else f'{p.mean_progress:.4f}'}
        with open(self.path, 'a', newline='') as f:
            writer = csv.writer(f)
            if new:
                writer.writerow(CURVE_FIELDS)
            writer.writerow([values.get(name, '') for name in fields])
            f.flush()
            os.fsync(f.fileno())


def progress_fraction(state, progress: tuple, where: str) -> Optional[float]:
    """How far through the task a driver's state is, in [0, 1], by `progress` = (extra, value at the task start,
    value at the goal) (PolicyNodeConfig.progress_measure); None for (). ValueError naming the extra when
    `where`'s states lack it."""
    if not progress:
        return None
    extra, start, goal = progress
    if extra not in state.extra_names:
        raise ValueError(f'parameter progress_extra = {extra!r}: not an extra of {where}\'s states '
                         f'{list(state.extra_names)}')
    value = state.extra_values[list(state.extra_names).index(extra)]
    return float(np.clip((value - start) / (goal - start), 0.0, 1.0))
