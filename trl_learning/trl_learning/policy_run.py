"""A training run of the policy in its run folder (no rclpy): what policy_node does between its start and its
exit, apart from talking to the other nodes.

- resume: policy.pt is loaded when there is one (a corrupt one is a ValueError naming it); when metrics.csv counts
  more env steps than the checkpoint (killed after its last save), the count goes on from metrics.csv, so it
  never runs backwards, and the weights come from policy.pt;
- train in one go, policy.pt saved (atomically) every checkpoint_every_steps while the workers train on (A3C.train's
  checkpoint: chunks would stop the workers and lose their running episodes) and at the end, however the run
  ends; every episode goes into metrics.csv and the statistics window;
- evaluate: the checkpoint from the task start, eval.json written.
"""
import pathlib
from typing import Callable, Optional, Tuple

from trl_learning.a3c import A3C
from trl_learning.checkpoint import atomic_json_save, load_checkpoint, save_checkpoint
from trl_learning.training_stats import MetricsCsv, StatsWindow

UNTIL_STOPPED = 10 ** 15  # the step count of a run with no step budget (max_env_steps 0): it ends when stopped


class PolicyRun:
    def __init__(self, a3c: A3C, run_dir: Optional[pathlib.Path], variant: str, stats_window: int, logger,
                 tensorboard: bool = False):
        """`tensorboard`: write TensorBoard scalars to run_dir/tensorboard (trl_learning.tensorboard_log)."""
        self.a3c, self.run_dir, self.variant, self.log = a3c, run_dir, variant, logger
        self.checkpoint = run_dir / 'policy.pt' if run_dir else None
        if self.checkpoint is not None and self.checkpoint.exists():
            load_checkpoint(self.checkpoint, a3c)  # ValueError names the file when it is corrupt
            logger.info(f'resumed from {self.checkpoint} at {a3c.global_steps} env steps')
        self.metrics = MetricsCsv(run_dir / 'metrics.csv') if run_dir is not None else None
        if self.metrics is not None and self.metrics.last_env_steps > a3c.global_steps:
            logger.info(f'metrics.csv counts {self.metrics.last_env_steps} env steps, the checkpoint '
                        f'{a3c.global_steps}: counting on from {self.metrics.last_env_steps}')
            a3c.global_steps = self.metrics.last_env_steps
        self.stats = StatsWindow(stats_window, a3c.global_steps, a3c.episodes)
        self.tensorboard = None
        if tensorboard and run_dir is not None:
            from trl_learning.tensorboard_log import TensorBoardLog
            self.tensorboard = TensorBoardLog(run_dir / 'tensorboard')

    def on_outcome(self, outcome) -> None:
        self.stats.add(outcome)
        if self.metrics is not None:
            self.metrics.append(outcome)
        if self.tensorboard is not None:
            self.tensorboard.episode(outcome)

    def on_task_start(self, point) -> None:
        """A task-start evaluation (TaskStartCurve's on_point)."""
        if self.tensorboard is not None:
            self.tensorboard.task_start(point)

    def save(self) -> None:
        if self.checkpoint is not None and self.a3c.global_steps:
            save_checkpoint(self.checkpoint, self.a3c, extra={'variant': self.variant})

    def train(self, train: Callable[[int, Tuple[int, Callable[[], None]]], None], checkpoint_every_steps: int,
              max_env_steps: int = 0, should_stop: Callable[[], bool] = lambda: False) -> None:
        """Train the run's env steps: the trainer, given (steps, checkpoint), runs A3C.train for that many with the
        run's factories and checkpoint=checkpoint, (checkpoint_every_steps, self.save); 0 max_env_steps: until
        should_stop()."""
        a3c = self.a3c
        try:
            if not should_stop() and (not max_env_steps or a3c.global_steps < max_env_steps):
                steps = max_env_steps - a3c.global_steps if max_env_steps else UNTIL_STOPPED
                train(steps, (checkpoint_every_steps, self.save))
        finally:
            self.save()
            if self.metrics is not None:
                self.metrics.close()
            if self.tensorboard is not None:
                self.tensorboard.close()
        self.log.info(f'stopped at {a3c.global_steps} env steps, {a3c.episodes} episodes')


def evaluate_checkpoint(a3c: A3C, env, run_dir: pathlib.Path, episodes: int,
                        should_stop: Optional[Callable[[], bool]] = None, out_name: str = 'eval.json') -> dict:
    """Load run_dir/policy.pt into `a3c` (its rng left alone), run `episodes` episodes from the task start
    (A3C.evaluate), write run_dir/<out_name> and return what it holds. An evaluation that should_stop cut short
    writes nothing (a file with fewer episodes would pass for the whole evaluation) and returns complete False."""
    checkpoint = run_dir / 'policy.pt'
    load_checkpoint(checkpoint, a3c, restore_rng=False)
    result = a3c.evaluate(env, episodes, should_stop)
    if result['mean_progress'] != result['mean_progress']:  # NaN: no progress measure; JSON has no NaN
        del result['mean_progress']
    result.update(checkpoint=str(checkpoint), env_steps_trained=a3c.global_steps)
    if result['episodes'] < episodes:
        return dict(result, complete=False)
    atomic_json_save(result, run_dir / out_name)
    return result
