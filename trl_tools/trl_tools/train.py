"""`trl train` and `trl eval`: run the node suite as separate processes and keep the run folder.

Run folder (runs/<task>-<time>/): params.yaml (every node's parameters, paths into the run folder relative to it)
and launcher.yaml, params.session.yaml (the same with absolute paths, rewritten at every start: what the nodes
get), goal.yaml and keyframes.yaml (written from the task), logs/<node>.log, policy.pt and tendency.pt
(checkpoints), curriculum.json (resume point), metrics.csv (per episode), phases.csv and phase_states.csv (per
phase), status.json, learning_curve.png/.svg, phase_scatter.png/.svg, eval.json, bag/ (with --record). A run
folder can be copied or moved: `--resume` runs it where it is now and writes nothing to the old place.

A full disk: the file that could not be written is named ("No space left on device writing <file>", from the
launcher or from the node that hit it) and the launcher exits 1; checkpoints are written atomically, so the
previous ones stay whole.
"""
import collections
import dataclasses
import json
import os
import pathlib
import sys
import time
from typing import List, Optional, Tuple

from trl_learning.checkpoint import NoSpaceError, atomic_text_save, no_space_error
from trl_tools import launch_plan
from trl_tools.supervisor import Running, Supervisor, exit_reason, last_line

PROGRESS_EVERY_S = 2.0


def _print(msg: str) -> None:
    print(msg, flush=True)


# ---------------------------------------------------------------------------------------------- run folder
def _make_task(cfg: launch_plan.RunSpec):
    """The task the sim nodes will run (their parameters in the config)."""
    from trl_sim.sim_config import SimNodeConfig
    from trl_sim.tasks import make_task
    sim = cfg.typed(SimNodeConfig, 'sim_node')
    return make_task(sim.task, seed=None if sim.seed < 0 else sim.seed, max_steps=sim.max_steps or None)


def _save_states(path: pathlib.Path, named, comment: str) -> None:
    from trl_common.state_files import save_states
    try:
        save_states(path, named, comment=comment)
    except OSError as exc:
        full = no_space_error(exc, path)
        if full is None:
            raise
        path.with_name(path.name + '.tmp').unlink(missing_ok=True)  # save_states' temporary file
        raise full from exc


def _copy_state_file(source, target: pathlib.Path, what: str) -> None:
    """An external driver's goal / keyframe file into the run folder, after checking it is a state file (its
    entries are checked against the driver's reset state by the curriculum node when it starts)."""
    from trl_common.task_types import read_entries
    read_entries(source, what)  # ValueError naming the file
    from trl_learning.checkpoint import atomic_text_save
    atomic_text_save(pathlib.Path(source).read_text(), target)


def write_demonstrations(cfg: launch_plan.RunSpec, run_dir: pathlib.Path) -> None:
    """<run>/demonstrations/<k>.yaml: trajectory k of trl_train.demonstrations, read as state files (against the
    task's state; an external driver's are copied after a format check). The policy node places every state
    on its driver at its start and refuses one the driver refuses, naming it."""
    files = launch_plan.demonstration_files(cfg)
    folder = run_dir / launch_plan.DEMONSTRATION_DIR
    from trl_common.state_files import load_states
    task = None if launch_plan.external(cfg) or not files else _make_task(cfg)
    for k, source in enumerate(files):
        if task is None:
            _copy_state_file(source, folder / f'{k}.yaml', 'demonstration state')
            continue
        named = load_states(source, task.get_state(), 'demonstration state')
        _save_states(folder / f'{k}.yaml', named, comment=f'demonstration trajectory {k} ({source}), in order')


def write_task_files(cfg: launch_plan.RunSpec, run_dir: pathlib.Path) -> None:
    """goal.yaml (and keyframes.yaml) from the task the sim nodes will run; with external drivers, copies of
    the files recorded on them (trl_train.goal, trl_train.keyframes); the demonstrations of the variants that
    use them (write_demonstrations)."""
    write_demonstrations(cfg, run_dir)
    if launch_plan.external(cfg):
        _copy_state_file(cfg.launch.goal, run_dir / 'goal.yaml', 'goal')
        if cfg.launch.keyframes:
            _copy_state_file(cfg.launch.keyframes, run_dir / 'keyframes.yaml', 'keyframe')
        return
    from trl_common.state_files import load_states
    from trl_sim.tasks import goal_of, shipped_keyframes
    task = _make_task(cfg)
    _save_states(run_dir / 'goal.yaml', [('goal', goal_of(task))], comment=f'goal state of {task.name}')
    keyframes = cfg.launch.keyframes
    if not keyframes:
        return
    if keyframes == 'shipped':
        named = shipped_keyframes(task)
    else:
        named = load_states(keyframes, task.get_state(), 'keyframe')
    _save_states(run_dir / 'keyframes.yaml', named, comment=f'keyframes of {task.name} ({keyframes})')


def _first_line(exc: BaseException, path=None) -> str:
    """`Type: first line of the message`; a ValueError that names `path` itself: just the rest of its line."""
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else ''
    if path is not None and isinstance(exc, ValueError) and text.startswith(f'{path}: '):
        return text[len(f'{path}: '):]
    return f'{type(exc).__name__}: {text}' if text else type(exc).__name__


def check_resumable(run_dir: pathlib.Path) -> launch_plan.RunSpec:
    """Every file a resume reads (the launcher or a node at its start), checked before anything starts: params.yaml
    and launcher.yaml, goal.yaml and keyframes.yaml, policy.pt, tendency.pt, curriculum.json, metrics.csv. The
    error is one line naming the file."""
    if not run_dir.is_dir():
        raise ValueError(f'{run_dir}: no such run folder')
    cfg = launch_plan.read_run_config(run_dir)
    curriculum = launch_plan.session_config(cfg, run_dir).params('curriculum_node')
    task = None
    for key, what in (('goal_file', 'goal state'), ('keyframes_file', 'keyframes')):
        if not curriculum.get(key):
            continue
        path = pathlib.Path(curriculum[key])
        if not path.is_file():
            raise ValueError(f'{path}: missing')
        if launch_plan.external(cfg):  # no trl_sim task to read it against: the curriculum node checks it
            from trl_common.task_types import read_entries
            try:
                read_entries(path, what)
            except ValueError as exc:
                raise ValueError(f'{path}: corrupt ({_first_line(exc, path)})') from exc
            continue
        if task is None:
            try:
                task = _make_task(cfg)
            except Exception as exc:
                raise ValueError(f'{run_dir / "params.yaml"}: the task of /**/sim_node cannot be made '
                                 f'({_first_line(exc)})') from exc
        from trl_common.state_files import load_states
        try:
            load_states(path, task.get_state(), what)
        except (OSError, ValueError) as exc:
            raise ValueError(f'{path}: corrupt ({_first_line(exc, path)})') from exc
    import torch
    from trl_learning.checkpoint import FORMAT
    for name in ('policy.pt', 'tendency.pt'):
        path = run_dir / name
        if path.exists():
            try:
                payload = torch.load(path, weights_only=True)
                if not isinstance(payload, dict):
                    raise ValueError('not a checkpoint')
                if name == 'policy.pt' and payload.get('format') != FORMAT:
                    raise ValueError(f'not a {FORMAT} file')
            except Exception as exc:
                raise ValueError(f'{path}: corrupt ({_first_line(exc)})') from exc
    state = run_dir / 'curriculum.json'
    if state.exists():
        try:
            if not isinstance(json.loads(state.read_text()), dict):
                raise ValueError('not a JSON object')
        except (OSError, ValueError) as exc:
            raise ValueError(f'{state}: corrupt ({_first_line(exc)})') from exc
    metrics = run_dir / 'metrics.csv'
    if metrics.exists() and metrics.stat().st_size:
        from trl_learning.training_stats import CSV_FIELDS
        try:
            with open(metrics, 'rb') as f:
                header = f.readline().decode().strip()
        except (OSError, UnicodeDecodeError) as exc:
            raise ValueError(f'{metrics}: corrupt ({_first_line(exc)})') from exc
        if header != ','.join(CSV_FIELDS):
            raise ValueError(f'{metrics}: corrupt (its first line is not the header {",".join(CSV_FIELDS)})')
    return cfg


def prepare(task: Optional[str], workers=None, variant=None, record=False, resume=None,
            runs_root='runs', envs=None, budget_steps=None, until=None,
            run_dir=None, drivers=None, storage=None, demonstrations=None,
            preset=None) -> (pathlib.Path, launch_plan.RunSpec):
    """The run folder and its config: a resumed one checked, or a new one made (`run_dir`: its place; default:
    a new folder under runs_root)."""
    if resume:
        run_dir = pathlib.Path(resume)
        cfg = check_resumable(run_dir)
        if task and task != cfg.name:
            raise ValueError(f'--resume {run_dir}: that run is of task {cfg.name}, not {task}')
        for flag, value, saved in (('--workers', workers, cfg.launch.workers),
                                   ('--variant', variant, cfg.launch.variant),
                                   ('--envs-per-worker', envs, launch_plan.envs_per_worker(cfg)),
                                   ('--budget-steps', budget_steps, cfg.launch.max_env_steps),
                                   ('--until', until, launch_plan.until(cfg)),
                                   ('--drivers', drivers, cfg.launch.drivers),
                                   ('--demonstrations', demonstrations and launch_plan.absolute_paths(demonstrations),
                                    cfg.launch.demonstrations),
                                   ('--preset', preset, cfg.launch.preset)):
            if value is not None and value != saved:
                raise ValueError(f'{flag} {value}: the run was made with {saved}; a resume keeps its config')
        launch_plan.set_record(cfg, record, storage)
        return run_dir, cfg
    cfg = launch_plan.task_config(task)
    run_dir = pathlib.Path(run_dir) if run_dir else launch_plan.new_run_dir(runs_root, cfg.name)
    cfg = launch_plan.resolve(cfg, run_dir, workers, variant, record, envs, budget_steps, until, drivers, storage,
                              demonstrations, preset)
    try:
        run_dir.mkdir(parents=True)
    except OSError as exc:
        raise no_space_error(exc, run_dir) or exc
    write_task_files(cfg, run_dir)
    launch_plan.write_params(cfg, run_dir / 'params.yaml')
    return run_dir, cfg


def no_space_note(run_dir: pathlib.Path, log: pathlib.Path) -> Optional[str]:
    """'No space left on device writing <file>' when a node died of a full disk: the file its log names, or (a
    node that could not even log it) the run folder, when its disk has less than 1 MiB left."""
    try:
        lines = log.read_text(errors='replace').splitlines()[-50:]
    except OSError:
        lines = []
    for line in reversed(lines):
        at = line.find('No space left on device writing ')
        if at >= 0:
            return line[at:].strip()
    try:
        st = os.statvfs(run_dir)
        nearly_full = st.f_bavail * st.f_frsize < 1 << 20
    except OSError:
        nearly_full = False
    if nearly_full or any('No space left on device' in line or '[Errno 28]' in line for line in lines):
        return f'No space left on device writing {run_dir}/ (its disk is full)'
    return None


def _node_ended(run_dir: pathlib.Path, dead: Running) -> str:
    """The launcher's line about a node that ended on its own: killed by a signal, out of disk, or its reason."""
    code = dead.proc.returncode
    if code is not None and code < 0:
        return f'trl train: {dead.spec.name} {exit_reason(code)} (log: {dead.log})'
    full = no_space_note(run_dir, dead.log)
    if full is not None:
        return f'trl train: {full} ({dead.spec.name} {exit_reason(code)}; log: {dead.log})'
    return f'trl train: {dead.spec.name} {exit_reason(code)}: {last_line(dead.log) or "no output"} (log: {dead.log})'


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


# ---------------------------------------------------------------------------------------------- train
def train(task: Optional[str], workers=None, variant=None, record=False, resume=None, runs_root='runs',
          max_minutes: Optional[float] = None, eval_episodes: Optional[int] = None, dry_run: bool = False,
          envs: Optional[int] = None, budget_steps: Optional[int] = None, until: Optional[str] = None,
          run_dir: Optional[str] = None, drivers: Optional[str] = None, storage: Optional[str] = None,
          demonstrations: Optional[list] = None, engine: str = 'suite', preset: Optional[str] = None,
          no_final_eval: bool = False) -> int:
    """`envs`: the policy node's a3c.envs_per_worker E (--envs-per-worker; default: the config's, else 1).
    `budget_steps`: stop after this many env steps (0: no budget); `until`: 'curriculum' (end when the
    curriculum is done) or 'task_start' (end when the task-start curve reaches the mastery threshold; the
    curriculum, once done, keeps handing out the task start). Either way the final evaluation from the task start
    judges the run: exit 0 only when it reaches the mastery threshold. `run_dir`: the new run's folder (default:
    a new one under runs_root). `drivers`: 'sim' (start sim nodes) or 'external' (wait for drivers already
    running; the goal and keyframes from trl_train.goal / keyframes). `storage`: the bag's with --record (sqlite3,
    mcap; default: the config's trl_train.record_storage, else sqlite3). `demonstrations`: state files, one
    trajectory each (trl_train.demonstrations), for the variants data_efficient and pbrs_demo. `engine`: 'suite'
    (the nodes) or 'embedded' (the same run in one process tree: trl_tools.embedded). `preset`: one of
    launch_plan.PRESETS ('paper': Alg. 2 as written). `no_final_eval`: end without the final evaluation
    (LaunchSpec.no_final_eval)."""
    try:
        return _train(task, workers, variant, record, resume, runs_root, max_minutes, eval_episodes, dry_run, envs,
                      budget_steps, until, run_dir, drivers, storage, demonstrations, engine, preset, no_final_eval)
    except NoSpaceError as exc:  # a file the launcher writes (the nodes were stopped on the way out)
        print(f'trl train: {exc}', file=sys.stderr)
        return 1


def mastery_threshold(cfg: launch_plan.RunSpec) -> float:
    """The curriculum's mastery threshold (TRLConfig's default when the config leaves it out): also the bar of
    the task-start curve and of the final evaluation."""
    from trl_learning.trl_config import TRLConfig
    return cfg.typed(TRLConfig, 'curriculum_node').mastery_threshold


def curve_reached(run_dir: pathlib.Path, threshold: float):
    """The first point of task_start_eval.csv at or above `threshold`, or None."""
    from trl_learning.task_start_eval import CURVE_FILE, read_curve
    return next((p for p in read_curve(run_dir / CURVE_FILE) if p.success_rate >= threshold), None)


def time_budget_s(cfg: launch_plan.RunSpec, max_minutes: Optional[float]) -> float:
    """--max-minutes, else trl_train.max_minutes, else 15 minutes: when a run stops unfinished."""
    return 60.0 * float(max_minutes if max_minutes is not None else cfg.launch.max_minutes)


def announce(cfg: launch_plan.RunSpec, run_dir: pathlib.Path, resumed: bool, engine: str) -> None:
    """The first line of a run: the task, variant, workers, engine, run folder and what ends it."""
    envs = launch_plan.envs_per_worker(cfg)
    budget_steps, threshold = cfg.launch.max_env_steps, mastery_threshold(cfg)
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
        self.end_on, self.threshold = launch_plan.until(cfg), mastery_threshold(cfg)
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


def _train(task, workers, variant, record, resume, runs_root, max_minutes, eval_episodes, dry_run, envs,
           budget_steps, until, run_dir, drivers, storage, demonstrations=None, engine='suite', preset=None,
           no_final_eval=False) -> int:
    from trl_tools.embedded import check_engine, train_embedded
    try:  # before the run folder is made: a refused start leaves nothing behind
        check_engine(engine, record=record)
        if engine == 'embedded':
            saved = launch_plan.read_run_config(pathlib.Path(resume)) if resume else launch_plan.task_config(task)
            check_engine(engine, external=(drivers or saved.launch.drivers) == 'external')
    except ValueError as exc:
        print(f'trl train: {exc}', file=sys.stderr)
        return 2
    if not dry_run and engine == 'suite':
        from trl_tools.ros.graph_check import refusal, running_suite
        found = running_suite()
        if found:  # before the run folder is made: a refused start leaves nothing behind
            print(f'trl train: {refusal(found)}', file=sys.stderr)
            return 2
    try:
        run_dir, cfg = prepare(task, workers, variant, record, resume, runs_root, envs, budget_steps, until, run_dir,
                               drivers, storage, demonstrations, preset)
    except ValueError as exc:
        print(f'trl train: {exc}', file=sys.stderr)
        return 2
    if cfg.launch.record:
        bag = run_dir.resolve() / 'bag'
        n = 1
        while bag.exists():  # a resumed run records a second bag next to the first
            n += 1
            bag = run_dir.resolve() / f'bag-{n}'
        cfg.launch.bag = str(bag)
    params = launch_plan.write_session_params(cfg, run_dir)  # absolute paths into the run folder where it is now
    nodes = launch_plan.plan(cfg)
    if engine == 'embedded' and not dry_run:
        return train_embedded(run_dir, cfg, time_budget_s(cfg, max_minutes),
                              int(eval_episodes or cfg.launch.eval_episodes), bool(resume),
                              bool(no_final_eval or cfg.launch.no_final_eval))
    if dry_run:
        _print(f'trl train: wrote {run_dir}/params.yaml, launcher.yaml, goal.yaml and {params.name} (what the '
               f'nodes get); the nodes would be:')
        for spec in nodes:
            _print('  ' + ' '.join(spec.command(params)))
        return 0
    budget_s = time_budget_s(cfg, max_minutes)
    budget_steps = cfg.launch.max_env_steps
    threshold = mastery_threshold(cfg)
    sup = Supervisor(run_dir, params)
    announce(cfg, run_dir, bool(resume), 'suite')
    watch = RunWatch(run_dir, cfg, budget_s)
    resumable = False
    try:
        if launch_plan.external(cfg) and not wait_for_drivers(cfg):
            return 2
        for spec in nodes:
            sup.start(spec)
        policy = next(r for r in sup.running if r.spec.name == 'policy_node')
        while True:
            dead = sup.dead()
            if dead is policy and dead.proc.returncode == 0 and budget_steps:
                ended = f'the budget of {budget_steps:,} env steps is spent'
                break
            if dead is not None:
                _print(_node_ended(run_dir, dead))
                sup.stop_all()
                return 1
            verdict = watch.check()
            if verdict is not None and verdict[0] in ('ended', 'out_of_time'):
                ended, resumable = verdict[1], verdict[0] == 'out_of_time'
                break
            if verdict is not None:
                _print(verdict[1])
                sup.stop_all()
                return 1
            time.sleep(0.2)
        wall = watch.elapsed()
        code = sup.stop(policy)  # saves policy.pt (or takes the exit code of one that ended at its budget)
        if code != 0:
            full = no_space_note(run_dir, policy.log)
            _print(f'trl train: {full} (policy_node {exit_reason(code)} while stopping)' if full else
                   f'trl train: policy_node {exit_reason(code)} while stopping: {last_line(policy.log)}')
            sup.stop_all()
            return 1
    except KeyboardInterrupt:  # the nodes had it too: each saves its files as it stops
        wall, ended, resumable = watch.elapsed(), STOPPED, True
        _print('')
        sup.stop_all()
    try:
        steps = finished_steps(run_dir)
        result, final_eval = None, final_eval_skipped(run_dir, no_final_eval or cfg.launch.no_final_eval)
        if final_eval is None:
            announce_final_eval(ended, wall, steps)
            try:
                result = run_eval(sup, run_dir, int(eval_episodes or cfg.launch.eval_episodes))
                final_eval = 'done' if result is not None else 'failed'
            except KeyboardInterrupt:  # a second Ctrl-C, or the first one, in the evaluation
                final_eval, ended, resumable = SKIPPED_BY_STOP, STOPPED, True
    finally:
        sup.stop_all()
    return judge(run_dir, cfg, wall, steps, ended, result, threshold, 'suite', final_eval, resumable)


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


def wait_for_drivers(cfg: launch_plan.RunSpec) -> bool:
    """External drivers: wait, with a progress line, until every driver the nodes will call serves the four
    services (up to the policy node's service_timeout_s); False (and one line naming what is missing) if not."""
    from trl_tools.ros.driver_wait import wait_for_drivers as wait
    prefixes = launch_plan.driver_prefixes(cfg)
    from trl_learning.policy_config import PolicyNodeConfig
    timeout_s = cfg.typed(PolicyNodeConfig, 'policy_node').service_timeout_s
    _print(f'trl train: waiting for {len(prefixes)} external drivers: {", ".join(prefixes)}')
    missing = wait(prefixes, timeout_s, _print)
    if missing:
        print(f'trl train: no driver after {timeout_s:.0f} s: {missing} (start it, or point policy_node '
              f'sim_node_format / curriculum_node driver at yours)', file=sys.stderr)
        return False
    return True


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


def other_task_overrides(task: str) -> Tuple[List[str], List[str]]:
    """The --ros-args of an evaluation on another task than the run's: (the sim node's, the policy node's).
    The sim node runs `task`; the policy node measures its progress_of(task) and writes eval_file(task)."""
    progress = progress_of(task)
    if progress:
        extra, start, end = progress
        policy = ['-p', f'progress_extra:={extra}', '-p', f'progress_from:={start!r}', '-p', f'progress_to:={end!r}']
    else:
        policy = ['-p', "progress_extra:=''"]
    return ['-p', f'task:={task}'], policy + ['-p', f'eval_file:={eval_file(task)}']


def run_eval(sup: Supervisor, run_dir: pathlib.Path, episodes: int, timeout_s: float = 600.0,
             task: Optional[str] = None) -> Optional[dict]:
    """Start a policy_node in mode eval next to worker 0's sim node (started here if it is not running; an
    external driver must be there). `task`: evaluate on that task instead of the run's (a sim node of its own,
    even if worker 0's runs; the result in eval-<task>.json)."""
    cfg = launch_plan.read_run_config(run_dir)
    sim_args, policy_args = other_task_overrides(task) if task else ([], [])
    if task:
        sim = launch_plan.plan(cfg, eval_only=True)[0]
        sup.start(dataclasses.replace(sim, name=f'sim_eval_{task}', extra=[*sim.extra, *sim_args]))
    elif not launch_plan.external(cfg) and not any(r.spec.name == 'sim_worker0' for r in sup.running):
        sup.start(launch_plan.plan(cfg, eval_only=True)[0])
    spec = launch_plan.NodeLaunch('policy_eval' + (f'_{task}' if task else ''), 'trl_learning', 'policy_node',
                                  '/trl_eval', ['-p', 'mode:=eval', '-p', f'eval_episodes:={episodes}', *policy_args])
    out = run_dir / eval_file(task)
    out.unlink(missing_ok=True)
    running = sup.start(spec)
    code = sup.wait(running, timeout_s)
    if code is None:
        _print(f'trl eval: no result after {timeout_s:.0f} s')
        sup.stop(running)
        return None
    sup.stop(running)
    if code != 0:
        full = no_space_note(run_dir, running.log)
        _print(f'trl eval: {full} (policy_node {exit_reason(code)})' if full else
               f'trl eval: policy_node {exit_reason(code)}: {last_line(running.log)}')
        return None
    result = read_json(out)
    if result is None:
        _print(f'trl eval: {out} was not written')
    return result


def evaluate(run: str, episodes: Optional[int] = None, task: Optional[str] = None, engine: str = 'suite') -> int:
    """`trl eval RUN [--task T]`: the run's policy from the task start of its own task, or of task T (its
    observations and actions must be the run's: Mario 1-2 for a policy trained on 1-1). `engine`: 'suite' (a
    policy node in mode eval beside a sim node) or 'embedded' (in this process)."""
    from trl_tools.embedded import check_engine, evaluate_embedded
    run_dir = pathlib.Path(run)
    try:
        check_engine(engine)
        if not run_dir.is_dir():
            raise ValueError(f'{run_dir}: no such run folder')
        cfg = launch_plan.read_run_config(run_dir)
        if not (run_dir / 'policy.pt').is_file():
            raise ValueError(f'{run_dir / "policy.pt"}: missing; the run has no trained policy yet')
        if task:
            if launch_plan.external(cfg):
                raise ValueError(f'--task {task}: the run trained on external drivers; --task starts a sim node '
                                 f'of that task, which needs the run\'s own sim nodes (drivers: sim)')
            other_task_overrides(task)
        check_engine(engine, external=launch_plan.external(cfg))
    except ValueError as exc:
        print(f'trl eval: {exc}', file=sys.stderr)
        return 2
    episodes = int(episodes or cfg.launch.eval_episodes)
    if engine == 'embedded':
        try:
            result = evaluate_embedded(run_dir, cfg, episodes, task)
        except ValueError as exc:
            print(f'trl eval: {exc}', file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print('trl eval: stopped by Ctrl-C', file=sys.stderr)
            return 130
        return said_eval(cfg, result, task)
    try:
        sup = Supervisor(run_dir, launch_plan.write_session_params(cfg, run_dir))
    except NoSpaceError as exc:
        print(f'trl eval: {exc}', file=sys.stderr)
        return 1
    try:
        result = run_eval(sup, run_dir, episodes, task=task)
    finally:
        sup.stop_all()
    return said_eval(cfg, result, task)


def said_eval(cfg: launch_plan.RunSpec, result: Optional[dict], task: Optional[str]) -> int:
    """The line `trl eval` prints about an evaluation (None: it failed, exit 1)."""
    if result is None:
        return 1
    trained_on = f' (a policy trained on {cfg.name})' if task else ''
    _print(f'trl eval: {task or cfg.name}{trained_on}: success rate {100 * result["success_rate"]:.0f} % '
           f'({result["successes"]}/{result["episodes"]} episodes from the task start'
           + (f', mean completion {100 * result["mean_progress"]:.0f} %' if 'mean_progress' in result else '')
           + f'), policy trained for {result["env_steps_trained"]:,} env steps')
    return 0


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
