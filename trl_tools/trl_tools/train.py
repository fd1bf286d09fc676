"""`trl train` and `trl eval`: run the node suite as separate processes and keep the run folder.

Run folder (runs/<task>-<time>/): params.yaml (every node's resolved parameters) and launcher.yaml, goal.yaml
and keyframes.yaml (written from the task), logs/<node>.log, policy.pt and tendency.pt (checkpoints),
curriculum.json (resume point), metrics.csv (per episode), phases.csv and phase_states.csv (per phase),
status.json, learning_curve.png, phase_scatter.png, eval.json, bag/ (with --record).
"""
import json
import os
import pathlib
import sys
import time
from typing import Optional

from trl_tools import launch_plan
from trl_tools.supervisor import Supervisor, last_line

PROGRESS_EVERY_S = 2.0


def _print(msg: str) -> None:
    print(msg, flush=True)


# ---------------------------------------------------------------------------------------------- run folder
def write_task_files(cfg: launch_plan.TaskConfig, run_dir: pathlib.Path) -> None:
    """goal.yaml (and keyframes.yaml) from the task the sim nodes will run."""
    from trl_sim.goals import goal_state
    from trl_sim.state_files import load_states, save_states
    from trl_sim.tasks import make_task
    sim = cfg.params('sim_node')
    seed = int(sim.get('seed', -1))
    task = make_task(str(sim.get('task', cfg.name)), seed=None if seed < 0 else seed,
                     max_steps=int(sim.get('max_steps', 0)) or None)
    save_states(run_dir / 'goal.yaml', [('goal', goal_state(task))], comment=f'goal state of {task.name}')
    keyframes = cfg.launcher.get('keyframes')
    if not keyframes:
        return
    if keyframes == 'shipped':
        if hasattr(task, 'scene'):
            from trl_sim.keyframe_files import load_keyframes
        else:
            from trl_sim.maze import load_keyframes
        named = load_keyframes(task)
    else:
        named = load_states(keyframes, task.get_state(), 'keyframe')
    save_states(run_dir / 'keyframes.yaml', named, comment=f'keyframes of {task.name} ({keyframes})')


def check_resumable(run_dir: pathlib.Path) -> launch_plan.TaskConfig:
    """Every file a resume reads, checked before anything starts; the error names the file."""
    if not run_dir.is_dir():
        raise ValueError(f'{run_dir}: no such run folder')
    cfg = launch_plan.read_run_config(run_dir)
    goal = run_dir / 'goal.yaml'
    if not goal.is_file():
        raise ValueError(f'{goal}: missing')
    import torch
    for name in ('policy.pt', 'tendency.pt'):
        path = run_dir / name
        if path.exists():
            try:
                payload = torch.load(path, weights_only=True)
                if not isinstance(payload, dict):
                    raise ValueError('not a checkpoint')
            except Exception as exc:
                raise ValueError(f'{path}: corrupt ({type(exc).__name__}: '
                                 f'{str(exc).splitlines()[0] if str(exc) else ""})') from exc
    state = run_dir / 'curriculum.json'
    if state.exists():
        try:
            json.loads(state.read_text())
        except (OSError, ValueError) as exc:
            raise ValueError(f'{state}: corrupt ({exc})') from exc
    return cfg


def prepare(task: Optional[str], workers=None, variant=None, record=False, resume=None,
            runs_root='runs') -> (pathlib.Path, launch_plan.TaskConfig):
    if resume:
        run_dir = pathlib.Path(resume)
        cfg = check_resumable(run_dir)
        if task and task != cfg.name:
            raise ValueError(f'--resume {run_dir}: that run is of task {cfg.name}, not {task}')
        for flag, value, saved in (('--workers', workers, cfg.launcher.get('workers')),
                                   ('--variant', variant, cfg.launcher.get('variant'))):
            if value is not None and value != saved:
                raise ValueError(f'{flag} {value}: the run was made with {saved}; a resume keeps its config')
        cfg.launcher['record'] = bool(record)
        return run_dir, cfg
    cfg = launch_plan.task_config(task)
    run_dir = launch_plan.new_run_dir(runs_root, cfg.name)
    cfg = launch_plan.resolve(cfg, run_dir, workers, variant, record)
    run_dir.mkdir(parents=True)
    write_task_files(cfg, run_dir)
    launch_plan.write_params(cfg, run_dir / 'params.yaml')
    return run_dir, cfg


# ---------------------------------------------------------------------------------------------- progress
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


def progress_line(run_dir: pathlib.Path, elapsed: float, budget_s: float) -> str:
    status = read_json(run_dir / 'status.json') or {}
    rows = tail_metrics(run_dir / 'metrics.csv')
    steps = int(rows[-1]['env_steps']) if rows else 0
    success = sum(r['success'] for r in rows) / len(rows) if rows else 0.0
    step_sum = sum(r['steps'] for r in rows)
    hint_rate = sum(r['hinted_steps'] for r in rows) / step_sum if step_sum else 0.0
    rate = steps / elapsed if elapsed > 0 else 0.0
    state = status.get('state', 'starting')
    line = (f'[{elapsed:5.0f} s] phase {status.get("phase_index", 0)} {state} (K {status.get("k", 0)}, '
            f'x {status.get("step_size", 0)}): start-set success {100 * status.get("success_rate", 0):.0f} % | '
            f'env steps {steps:,} ({rate:.0f}/s) | last {len(rows)} episodes {100 * success:.0f} % | '
            f'hint rate {hint_rate:.2f}')
    progress = float(status.get('progress') or 0.0)
    if state in ('final', 'done'):
        line += ' | ETA: final stage (task-start episodes until the mastery threshold)'
    elif progress >= 0.05:  # rough: the distance the phases have covered from the goal to the task start
        line += f' | ETA ~{elapsed * (1 - progress) / progress / 60:.1f} min ({100 * progress:.0f} % of the way)'
    else:
        line += ' | ETA: unknown yet'
    return line + f' | budget left {max(0.0, budget_s - elapsed) / 60:.1f} min'


# ---------------------------------------------------------------------------------------------- train
def train(task: Optional[str], workers=None, variant=None, record=False, resume=None, runs_root='runs',
          max_minutes: Optional[float] = None, eval_episodes: Optional[int] = None, dry_run: bool = False) -> int:
    try:
        run_dir, cfg = prepare(task, workers, variant, record, resume, runs_root)
    except ValueError as exc:
        print(f'trl train: {exc}', file=sys.stderr)
        return 2
    if dry_run:
        _print(f'trl train: wrote {run_dir}/params.yaml, launcher.yaml, goal.yaml; the nodes would be:')
        for spec in launch_plan.plan(cfg):
            _print('  ' + ' '.join(spec.command(run_dir / 'params.yaml')))
        return 0
    budget_s = 60.0 * float(max_minutes if max_minutes is not None else cfg.launcher.get('max_minutes', 15.0))
    params = run_dir / 'params.yaml'
    sup = Supervisor(run_dir, params)
    if cfg.launcher.get('record'):
        bag = run_dir / 'bag'
        n = 1
        while bag.exists():  # a resumed run records a second bag next to the first
            n += 1
            bag = run_dir / f'bag-{n}'
        cfg.launcher['bag'] = str(bag)
    nodes = launch_plan.plan(cfg)
    for spec in nodes:
        if spec.name == 'recorder':
            spec.extra[-1] = f'output:={cfg.launcher["bag"]}'
    _print(f'trl train: {cfg.name}, variant {cfg.launcher.get("variant")}, {cfg.launcher.get("workers")} workers; '
           f'run folder {run_dir}{" (resumed)" if resume else ""}')
    start = time.monotonic()
    last_progress = 0.0
    try:
        for spec in nodes:
            sup.start(spec)
        while True:
            dead = sup.dead()
            if dead is not None:
                reason = last_line(dead.log) or 'no output'
                _print(f'trl train: {dead.spec.name} exited with code {dead.proc.returncode}: {reason} '
                       f'(log: {dead.log})')
                sup.stop_all()
                return 1
            status = read_json(run_dir / 'status.json') or {}
            elapsed = time.monotonic() - start
            if time.monotonic() - last_progress >= PROGRESS_EVERY_S:
                last_progress = time.monotonic()
                _print(progress_line(run_dir, elapsed, budget_s))
            if status.get('state') == 'done':
                break
            if status.get('state') == 'failed':
                _print(f'trl train: the curriculum failed: {status.get("message")}')
                sup.stop_all()
                return 1
            if elapsed > budget_s:
                _print(f'trl train: not done after {budget_s / 60:.1f} min (the time budget); stopped. '
                       f'Continue with: trl train --resume {run_dir}')
                sup.stop_all()
                finish_plots(run_dir)
                return 1
            time.sleep(0.2)
        wall = time.monotonic() - start
        policy = next(r for r in sup.running if r.spec.name == 'policy_node')
        code = sup.stop(policy)  # saves policy.pt
        if code != 0:
            _print(f'trl train: policy_node exited with code {code} while stopping: {last_line(policy.log)}')
            sup.stop_all()
            return 1
        rows = tail_metrics(run_dir / 'metrics.csv', 1)
        steps = int(rows[-1]['env_steps']) if rows else 0
        _print(f'trl train: curriculum done in {wall:.0f} s, {steps:,} env steps; evaluating from the task start')
        episodes = int(eval_episodes or cfg.launcher.get('eval_episodes', 50))
        result = run_eval(sup, run_dir, episodes)
    except KeyboardInterrupt:
        sup.stop_all()
        _print(f'\ntrl train: stopped by Ctrl-C; continue with: trl train --resume {run_dir}')
        return 130
    finally:
        sup.stop_all()
    finish_plots(run_dir)
    if result is None:
        return 1
    summary = {'task': cfg.name, 'variant': cfg.launcher.get('variant'), 'workers': cfg.launcher.get('workers'),
               'wall_s': round(wall, 1), 'env_steps': steps, 'eval_success_rate': result['success_rate']}
    (run_dir / 'summary.json').write_text(json.dumps(summary, indent=2) + '\n')
    _print(f'trl train: done. {cfg.name}: {100 * result["success_rate"]:.0f} % of {result["episodes"]} episodes '
           f'from the task start succeed, after {wall:.0f} s and {steps:,} env steps. Run folder: {run_dir}')
    return 0


def run_eval(sup: Supervisor, run_dir: pathlib.Path, episodes: int, timeout_s: float = 600.0) -> Optional[dict]:
    """Start a policy_node in mode eval next to worker 0's sim node (started here if it is not running)."""
    if not any(r.spec.name == 'sim_worker0' for r in sup.running):
        cfg = launch_plan.read_run_config(run_dir)
        sup.start(launch_plan.plan(cfg, eval_only=True)[0])
    spec = launch_plan.NodeLaunch('policy_eval', 'trl_learning', 'policy_node', '/trl_eval',
                                  ['-p', 'mode:=eval', '-p', f'eval_episodes:={episodes}'])
    (run_dir / 'eval.json').unlink(missing_ok=True)
    running = sup.start(spec)
    code = sup.wait(running, timeout_s)
    if code is None:
        _print(f'trl eval: no result after {timeout_s:.0f} s')
        sup.stop(running)
        return None
    sup.stop(running)
    if code != 0:
        _print(f'trl eval: policy_node exited with code {code}: {last_line(running.log)}')
        return None
    result = read_json(run_dir / 'eval.json')
    if result is None:
        _print(f'trl eval: {run_dir / "eval.json"} was not written')
    return result


def evaluate(run: str, episodes: Optional[int] = None) -> int:
    run_dir = pathlib.Path(run)
    try:
        if not run_dir.is_dir():
            raise ValueError(f'{run_dir}: no such run folder')
        cfg = launch_plan.read_run_config(run_dir)
        if not (run_dir / 'policy.pt').is_file():
            raise ValueError(f'{run_dir / "policy.pt"}: missing; the run has no trained policy yet')
    except ValueError as exc:
        print(f'trl eval: {exc}', file=sys.stderr)
        return 2
    sup = Supervisor(run_dir, run_dir / 'params.yaml')
    try:
        result = run_eval(sup, run_dir, int(episodes or cfg.launcher.get('eval_episodes', 50)))
    finally:
        sup.stop_all()
    if result is None:
        return 1
    _print(f'trl eval: {cfg.name}: success rate {100 * result["success_rate"]:.0f} % '
           f'({result["successes"]}/{result["episodes"]} episodes from the task start), '
           f'policy trained for {result["env_steps_trained"]:,} env steps')
    return 0


def finish_plots(run_dir: pathlib.Path) -> None:
    from trl_tools import plots
    try:
        written = plots.write_run_plots(run_dir)
    except Exception as exc:  # a plot must not turn a finished run into a failure
        _print(f'trl train: plots not written: {type(exc).__name__}: {exc}')
        return
    for path in written:
        _print(f'trl train: wrote {path}')
