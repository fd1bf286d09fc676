"""Training statistics of the policy node (no rclpy): a window over finished episodes, and the metrics CSV.

The CSV has one row per episode and is flushed row by row, so a crash loses at most the row being written;
a resumed run appends to it. `trl train` reads it for live progress and the learning curve.
"""
import collections
import csv
import dataclasses
import pathlib
import time
from typing import Deque, Optional

from trl_learning.a3c import EpisodeOutcome
from trl_learning.checkpoint import drop_torn_last_line

CSV_FIELDS = ['wall_time', 'env_steps', 'worker', 'phase_index', 'start_id', 'success', 'steps', 'task_return',
              'tendency_return', 'hinted_steps']


@dataclasses.dataclass
class Snapshot:
    env_steps: int
    episodes: int
    steps_per_second: float
    success_rate: float
    window_episodes: int
    mean_task_return: float
    mean_tendency_return: float
    hint_rate: float
    phase_index: int


class StatsWindow:
    def __init__(self, window: int = 50, env_steps: int = 0, episodes: int = 0):
        if window < 1:
            raise ValueError(f'stats window = {window}: must be >= 1')
        self.recent: Deque[EpisodeOutcome] = collections.deque(maxlen=window)
        self.env_steps, self.episodes, self.phase_index = env_steps, episodes, 0
        self._rate_mark = (time.monotonic(), env_steps)
        self._rate = 0.0

    def add(self, outcome: EpisodeOutcome) -> None:
        self.recent.append(outcome)
        self.episodes += 1
        self.env_steps = max(self.env_steps, int(outcome.global_steps))
        self.phase_index = int(outcome.phase_index)

    def snapshot(self, now: Optional[float] = None) -> Snapshot:
        now = time.monotonic() if now is None else now
        t0, s0 = self._rate_mark
        if now - t0 >= 1.0:  # steps/s over at least a second
            self._rate = (self.env_steps - s0) / (now - t0)
            self._rate_mark = (now, self.env_steps)
        n = len(self.recent)
        steps = sum(o.steps for o in self.recent)
        return Snapshot(
            env_steps=self.env_steps, episodes=self.episodes, steps_per_second=self._rate,
            success_rate=sum(o.success for o in self.recent) / n if n else 0.0, window_episodes=n,
            mean_task_return=sum(o.task_return for o in self.recent) / n if n else 0.0,
            mean_tendency_return=sum(o.total_return - o.task_return for o in self.recent) / n if n else 0.0,
            hint_rate=sum(o.hinted_steps for o in self.recent) / steps if steps else 0.0,
            phase_index=self.phase_index)


class MetricsCsv:
    """metrics.csv, one row per episode, appended and flushed row by row. Opening an existing file (a resumed
    run) first cuts a half-written last row (a kill mid-write), so the next row starts on a line of its own;
    `last_env_steps` is the step count of its last row, which a resumed learner continues from."""

    def __init__(self, path):
        self.path = pathlib.Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.last_env_steps = 0
        if self.path.exists():
            self._repair()
        new = not self.path.exists() or self.path.stat().st_size == 0
        self._file = open(self.path, 'a', newline='')
        self._writer = csv.writer(self._file)
        if new:
            self._writer.writerow(CSV_FIELDS)
            self._file.flush()

    def _repair(self) -> None:
        drop_torn_last_line(self.path)
        rows = read_metrics(self.path)
        if rows:
            self.last_env_steps = int(max(r['env_steps'] for r in rows))

    def append(self, o: EpisodeOutcome) -> None:
        self._writer.writerow([f'{o.wall_time:.3f}', o.global_steps, o.worker, o.phase_index, o.start_id,
                               int(o.success), o.steps, f'{o.task_return:.6g}',
                               f'{o.total_return - o.task_return:.6g}', o.hinted_steps])
        self._file.flush()

    def close(self) -> None:
        self._file.close()


def read_metrics(path) -> list:
    """The CSV's rows as dicts of numbers (a half-written last row is skipped)."""
    rows = []
    with open(path, newline='') as f:
        for row in csv.DictReader(f):
            try:
                rows.append({k: float(v) for k, v in row.items()})
            except (TypeError, ValueError):
                continue
    return rows
