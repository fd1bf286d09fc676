"""TensorBoard scalars of a training run (no rclpy): what SB3 and CleanRL users open first.

    tensorboard --logdir <run>/tensorboard

The policy node's main process writes them from what it gets anyway: every finished episode (EpisodeOutcome,
its env-step count at the x axis) and every task-start evaluation (TaskStartCurve's points). Scalars:
  episode/task_return, episode/shaped_return (task reward plus the tendency term), episode/success,
  episode/length, episode/hint_rate (steps whose reward got a tendency hint / steps), curriculum/phase (the
  start state's phase), loss/policy, loss/value, loss/entropy (per step, the mean of the episode's updates;
  loss/entropy_coef the entropy bonus's coefficient, which A3CConfig.entropy_target adapts;
  with curiosity also loss/icm_inverse and loss/icm_forward),
  eval/task_start_success, eval/task_start_mean_steps, time/env_steps_per_s (over the last RATE_WINDOW_S of
  episodes). A resumed run appends to the same folder: its steps go on from the checkpoint's count.
"""
import collections
import pathlib

RATE_WINDOW_S = 20.0


class TensorBoardLog:
    def __init__(self, log_dir: pathlib.Path):
        try:
            from torch.utils.tensorboard import SummaryWriter
        except ImportError as exc:  # torch's writer needs the tensorboard package
            raise ValueError(f'parameter tensorboard = true: {exc} (install the tensorboard package, or set '
                             f'tensorboard false)') from exc
        self.log_dir = pathlib.Path(log_dir)
        self.writer = SummaryWriter(str(self.log_dir), flush_secs=10)
        self._recent = collections.deque()  # (wall time, env steps) of the episodes of the last RATE_WINDOW_S

    def episode(self, o) -> None:
        """Log one finished episode: an a3c.EpisodeOutcome, its global_steps set by A3C.train."""
        step, add = int(o.global_steps), self.writer.add_scalar
        add('episode/task_return', o.task_return, step)
        add('episode/shaped_return', o.total_return, step)
        add('episode/success', float(o.success), step)
        add('episode/length', o.steps, step)
        add('episode/hint_rate', o.hinted_steps / max(1, o.steps), step)
        add('curriculum/phase', o.phase_index, step)
        add('loss/policy', o.policy_loss, step)
        add('loss/value', o.value_loss, step)
        add('loss/entropy', o.entropy, step)
        add('loss/entropy_coef', o.entropy_coef, step)
        if o.icm_inverse_loss is not None:  # a curious learner (trl_learning.curiosity)
            add('loss/icm_inverse', o.icm_inverse_loss, step)
            add('loss/icm_forward', o.icm_forward_loss, step)
        self._recent.append((o.wall_time, step))
        while self._recent and self._recent[0][0] < o.wall_time - RATE_WINDOW_S:
            self._recent.popleft()
        (t0, s0), (t1, s1) = self._recent[0], self._recent[-1]
        if t1 > t0:
            add('time/env_steps_per_s', (s1 - s0) / (t1 - t0), step)

    def task_start(self, point) -> None:
        """One task-start evaluation (trl_learning.task_start_eval.CurvePoint)."""
        self.writer.add_scalar('eval/task_start_success', point.success_rate, point.env_steps)
        self.writer.add_scalar('eval/task_start_mean_steps', point.mean_steps, point.env_steps)
        if point.mean_progress == point.mean_progress:  # not NaN: the task measures progress (Mario's completion)
            self.writer.add_scalar('eval/task_start_progress', point.mean_progress, point.env_steps)

    def close(self) -> None:
        self.writer.flush()
        self.writer.close()
