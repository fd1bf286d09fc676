"""What both engines of `trl train` do while a run goes and when it ends (no rclpy): the progress line, the
watch over the curriculum's status, the task-start curve and the time budget (RunWatch), and the end of every
run, however it ended (the step or time budget, the curriculum, the curve, a stop): the final evaluation's
bookkeeping, summary.json, the plots and the last line (judge). trl_tools.train (the suite) and
trl_tools.embedded (one process tree) both end their runs here.
"""
import collections
import json
import os
import pathlib
import time
from typing import Optional, Tuple

from trl_learning.checkpoint import atomic_text_save, no_space_error
from trl_tools import launch_plan


PROGRESS_EVERY_S = 2.0


def _print(msg: str) -> None:
    print(msg, flush=True)


# ---------------------------------------------------------------------------------------------- progress
def read_status(run_dir: pathlib.Path, since: float) -> dict:
    """The curriculum's status.json, if this launch's curriculum wrote it (wall_time >= since); else {}. A resumed
    run's folder still holds the last run's status, 'failed' or 'training', until the new node writes its own."""
    status = read_json(run_dir / 'status.json') or {}
    return status if float(status.get('wall_time', 0.0)) >= since else {}


def read_json(path: pathlib.Path) -> Optional[dict]:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def tail_metrics(path: pathlib.Path, rows: int = 50) -> list:
    """The last `rows` complete rows of metrics.csv, read from the end of the file."""
    try:
        with open(path, 'rb') as f:
            header = f.readline().decode().strip().split(',')
            f.seek(0, os.SEEK_END)
            size = f.tell()
            f.seek(max(len(header), size - 200 * (rows + 1)))
            lines = f.read().decode(errors='replace').splitlines()[1:]
    except OSError:
        return []
    out = []
    for line in lines[-rows:]:
        values = line.split(',')
        if len(values) == len(header):
            try:
                out.append(dict(zip(header, map(float, values))))
            except ValueError:
                continue
    return out


class RecentRate:
    """Env steps per second over the last `window_s` seconds (the progress line's rate: the average since the
    start hides a run that slowed down or sped up)."""

    def __init__(self, window_s: float = 20.0):
        self.window_s, self.points = window_s, collections.deque()

    def rate(self, now: float, steps: int) -> float:
        self.points.append((now, steps))
        while len(self.points) > 2 and now - self.points[1][0] >= self.window_s:
            self.points.popleft()  # keep the newest point at least window_s old
        t0, s0 = self.points[0]
        return (steps - s0) / (now - t0) if now > t0 else 0.0


NO_CURRICULUM_STARTS = {'plain_a3c': 'no curriculum (every episode from the task start)',
                        'pbrs_demo': 'no curriculum, PBRS from the demonstration (every episode from the task start)',
                        'data_efficient': 'no curriculum, data-efficient RL (episodes start on the demonstration)',
                        'curiosity': 'no curriculum, curiosity (ICM; every episode from the task start)'}


def progress_line(run_dir: pathlib.Path, elapsed: float, budget_s: float, curriculum: bool = True,
                  recent: Optional[RecentRate] = None, variant: str = '') -> str:
    """`recent`: the rate over its window (else the average since the start). The ETA is shown only where it
    can be estimated (the curriculum's progress towards the task start, or its final stage). `variant`: the
    run's (without a curriculum, the line says where its episodes start)."""
    from trl_learning.task_start_eval import CURVE_FILE, read_curve
    status = read_json(run_dir / 'status.json') or {}
    rows = tail_metrics(run_dir / 'metrics.csv')
    steps = int(rows[-1]['env_steps']) if rows else 0
    success = sum(r['success'] for r in rows) / len(rows) if rows else 0.0
    step_sum = sum(r['steps'] for r in rows)
    hint_rate = sum(r['hinted_steps'] for r in rows) / step_sum if step_sum else 0.0
    rate = recent.rate(time.monotonic(), steps) if recent is not None else steps / elapsed if elapsed > 0 else 0.0
    state = status.get('state', 'starting')
    curve = read_curve(run_dir / CURVE_FILE)
    at_start = (f'task start {100 * curve[-1].success_rate:.0f} % (at {curve[-1].env_steps:,})' if curve
                else 'task start not evaluated yet')
    head = (f'phase {status.get("phase_index", 0)} {state} (K {status.get("k", 0)}, x {status.get("step_size", 0)}): '
            f'start-set success {100 * status.get("success_rate", 0):.0f} %' if curriculum
            else NO_CURRICULUM_STARTS.get(variant, NO_CURRICULUM_STARTS['plain_a3c']))
    line = (f'[{elapsed:5.0f} s] {head} | env steps {steps:,} ({rate:.0f}/s) | last {len(rows)} episodes '
            f'{100 * success:.0f} % | {at_start} | hint rate {hint_rate:.2f}')
    progress = float(status.get('progress') or 0.0)
    if curriculum and state == 'extending' and status.get('message'):
        line += f' | {status["message"]}'  # how far Alg. 2 has got: candidates measured so far
    if curriculum and state in ('final', 'done'):
        line += ' | ETA: final stage (task-start episodes until the mastery threshold)'
    elif curriculum and progress >= 0.05:  # rough: the distance the phases have covered from goal to task start
        line += f' | ETA ~{elapsed * (1 - progress) / progress / 60:.1f} min ({100 * progress:.0f} % of the way)'
    return line + f' | budget left {max(0.0, budget_s - elapsed) / 60:.1f} min'


def curve_reached(run_dir: pathlib.Path, threshold: float):
    """The first point of task_start_eval.csv at or above `threshold`, or None."""
    from trl_learning.task_start_eval import CURVE_FILE, read_curve
    return next((p for p in read_curve(run_dir / CURVE_FILE) if p.success_rate >= threshold), None)


def announce(cfg: launch_plan.RunSpec, run_dir: pathlib.Path, resumed: bool, engine: str) -> None:
    """The first line of a run: the task, variant, workers, engine, run folder and what ends it."""
    envs = launch_plan.envs_per_worker(cfg)
    budget_steps, threshold = cfg.launch.max_env_steps, launch_plan.mastery_threshold(cfg)
    _print(f'trl train: {cfg.name}, variant {cfg.launch.variant}, {cfg.launch.workers} workers'
           f'{f" x {envs} environments" if envs > 1 else ""}, engine {engine}; run folder {run_dir}'
           f'{" (resumed)" if resumed else ""}'
           + (f'; until the task-start curve reaches {threshold:.0%}' if launch_plan.until(cfg) == 'task_start'
              else '')
           + (f'; budget {budget_steps:,} env steps' if budget_steps else ''))


class RunWatch:
    """What ends a run, the same under either engine, checked a few times a second: the progress line every
    PROGRESS_EVERY_S, then the curriculum done (trl_train.until curriculum) or failed, the task-start curve at
    the mastery threshold (until task_start), the time budget. The step budget is the policy's own end."""

    def __init__(self, run_dir: pathlib.Path, cfg: launch_plan.RunSpec, budget_s: float):
        self.run_dir, self.cfg, self.budget_s = run_dir, cfg, budget_s
        self.end_on, self.threshold = launch_plan.until(cfg), launch_plan.mastery_threshold(cfg)
        self.start, self.launched_at = time.monotonic(), time.time()
        self.last_progress, self.recent, self.done_said = 0.0, RecentRate(), False

    def elapsed(self) -> float:
        return time.monotonic() - self.start

    def check(self) -> Optional[Tuple[str, str]]:
        """None (go on), or (verdict, line): ('ended', why: the run is judged next), ('failed', the line to print:
        exit 1) or ('out_of_time', why: the run is judged next, and can be resumed)."""
        run_dir, cfg = self.run_dir, self.cfg
        status = read_status(run_dir, self.launched_at)
        elapsed = self.elapsed()
        if time.monotonic() - self.last_progress >= PROGRESS_EVERY_S:
            self.last_progress = time.monotonic()
            _print(progress_line(run_dir, elapsed, self.budget_s, launch_plan.uses_curriculum(cfg), self.recent,
                                 cfg.launch.variant))
        if status.get('state') == 'done':
            if self.end_on == 'curriculum':
                return 'ended', 'the curriculum is done'
            if not self.done_said:
                self.done_said = True
                _print(f'trl train: curriculum done; training on from the task start until the task-start '
                       f'curve reaches {self.threshold:.0%}')
        if status.get('state') == 'failed':
            return 'failed', f'trl train: the curriculum failed: {status.get("message")}'
        if self.end_on == 'task_start':
            point = curve_reached(run_dir, self.threshold)
            if point is not None:
                return 'ended', (f'the task-start curve reached {100 * point.success_rate:.0f} % at '
                                 f'{point.env_steps:,} env steps')
        if elapsed > self.budget_s:
            return 'out_of_time', f'the time budget of {self.budget_s / 60:g} min is spent'

        return None


STOPPED = 'stopped by Ctrl-C'  # summary.json's `ended` of a run that a stop ended (it can be resumed)


SKIPPED_BY_STOP = 'skipped: stopped by Ctrl-C'


def final_eval_skipped(run_dir: pathlib.Path, no_final_eval: bool) -> Optional[str]:
    """summary.json's final_eval when the final evaluation does not run (--no-final-eval, or a stop before the
    first checkpoint); None: it runs."""
    if no_final_eval:
        return 'skipped: --no-final-eval'
    return None if (run_dir / 'policy.pt').is_file() else 'skipped: no policy.pt yet'


def finished_steps(run_dir: pathlib.Path) -> int:
    """The env steps of metrics.csv's last row (finished episodes only; the checkpoint's own count comes with
    the evaluation)."""
    rows = tail_metrics(run_dir / 'metrics.csv', 1)
    return int(rows[-1]['env_steps']) if rows else 0


def announce_final_eval(ended: str, wall: float, steps: int) -> None:
    _print(f'trl train: {ended}, after {wall:.0f} s ({steps:,} env steps in finished episodes); evaluating '
           f'from the task start' + (' (Ctrl-C again skips it)' if ended == STOPPED else ''))


def judge(run_dir: pathlib.Path, cfg: launch_plan.RunSpec, wall: float, steps: int, ended: str,
          result: Optional[dict], threshold: float, engine: str, final_eval: str = 'done',
          resumable: bool = False) -> int:
    """The end of a run under either engine, whichever ended it (`ended`: the step or time budget, the
    curriculum, the curve, a stop): the plots, summary.json and the last line. `result`: eval.json's content when
    the final evaluation ran (`final_eval` 'done'), else None ('failed', or 'skipped: ...'). Exit 130 after a stop
    (ended STOPPED); else 0 only when the run reached the mastery threshold: in the final evaluation, or in the
    task-start curve when that was skipped. `resumable`: a run its time budget or a stop ended, which `trl train
    --resume` continues."""
    plotted = finish_plots(run_dir)
    reached = curve_reached(run_dir, threshold)
    if result is not None:  # the checkpoint's count: metrics.csv's is the last *finished* episode's, short by
        steps = max(steps, int(result.get('env_steps_trained', 0)))  # the episodes still running at the stop
    mastered = result['success_rate'] >= threshold if result is not None else None
    summary = {'task': cfg.name, 'variant': cfg.launch.variant, 'workers': cfg.launch.workers,
               'engine': engine, 'wall_s': round(wall, 1), 'env_steps': steps, 'ended': ended,
               'final_eval': final_eval, 'mastery_threshold': threshold, 'mastered': mastered,
               'curve_steps_to_threshold': reached.env_steps if reached else None}
    if result is not None:
        summary.update(eval_success_rate=result['success_rate'], eval_episodes=result['episodes'])
        if 'mean_progress' in result:  # a task that measures progress (PolicyNodeConfig.progress_extra): Mario
            summary['eval_mean_progress'] = result['mean_progress']
    atomic_text_save(json.dumps(summary, indent=2) + '\n', run_dir / 'summary.json')
    again = f'; continue with: trl train --resume {run_dir}' if resumable and ended != STOPPED else ''
    if result is None:
        curve = (f'the task-start curve reached {threshold:.0%} at {reached.env_steps:,} env steps' if reached
                 else f'the task-start curve did not reach {threshold:.0%}')
        _print(f'trl train: {ended}; final evaluation {final_eval}; {curve}, after {wall:.0f} s and {steps:,} env '
               f'steps. Run folder: {run_dir}{again}')
        code = 0 if reached and final_eval != 'failed' else 1
    else:
        progress = (f' (mean completion {100 * result["mean_progress"]:.0f} %)' if 'mean_progress' in result
                    else '')
        line = (f'{cfg.name}: {100 * result["success_rate"]:.0f} % of {result["episodes"]} episodes from the task '
                f'start succeed{progress}, after {wall:.0f} s and {steps:,} env steps. Run folder: {run_dir}{again}')
        if not mastered:  # the final evaluation is the judge, not the curriculum's window
            _print(f'trl train: NOT MASTERED: {line} (below the mastery threshold {threshold:.0%})')
        else:
            _print(f'trl train: done. {line}')
        code = 0 if mastered else 1
    if ended == STOPPED:
        _print(f'trl train: stopped by Ctrl-C; continue with: trl train --resume {run_dir}')
        return 130
    return code if plotted else 1


def eval_file(task: Optional[str] = None) -> str:
    """The file in the run folder that an evaluation writes: eval.json on the run's own task, eval-<task>.json on
    another (`trl eval RUN --task T`)."""
    return 'eval.json' if not task else f'eval-{task}.json'


def progress_of(task: str) -> tuple:
    """The task-start evaluation's progress measure on `task` (PolicyNodeConfig's progress_extra, _from, _to):
    a Mario level's completion degree (trl_sim.mario.progress_span), () for any other task. ValueError (one
    line) for an unknown task, or a Mario level whose length is not measured."""
    from trl_sim.tasks import entry_for
    entry, args = entry_for(task)  # an unknown task lists the known ones
    if entry.name != 'mario':
        return ()
    from trl_sim.mario import progress_span
    start, end = progress_span(args['level'])
    return 'x', start, end


def finish_plots(run_dir: pathlib.Path) -> bool:
    """The run's plots; False only for a full disk (that fails the run, as for every run file)."""
    from trl_tools import plots
    try:
        written = plots.write_run_plots(run_dir)
    except Exception as exc:  # a plot must not turn a finished run into a failure, but a full disk does
        full = no_space_error(exc, getattr(exc, 'filename', None) or run_dir)
        _print(f'trl train: {full}' if full else f'trl train: plots not written: {type(exc).__name__}: {exc}')
        return full is None
    for path in written:
        _print(f'trl train: wrote {path}')
    if (run_dir / 'tensorboard').is_dir():
        _print(f'trl train: TensorBoard scalars in {run_dir / "tensorboard"}: tensorboard --logdir '
               f'{run_dir / "tensorboard"}')
    return True
