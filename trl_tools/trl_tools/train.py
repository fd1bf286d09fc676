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
import dataclasses
import json
import os
import pathlib
import sys
import time
from typing import List, Optional, Tuple

from trl_learning.checkpoint import NoSpaceError, no_space_error
from trl_tools import launch_plan
from trl_tools.run_end import (STOPPED, SKIPPED_BY_STOP, RunWatch, _print, announce, announce_final_eval,
                               eval_file, final_eval_skipped, finished_steps, judge, progress_of, read_json)
from trl_tools.supervisor import Running, Supervisor, exit_reason, last_line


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


def time_budget_s(cfg: launch_plan.RunSpec, max_minutes: Optional[float]) -> float:
    """--max-minutes, else trl_train.max_minutes, else 15 minutes: when a run stops unfinished."""
    return 60.0 * float(max_minutes if max_minutes is not None else cfg.launch.max_minutes)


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
    threshold = launch_plan.mastery_threshold(cfg)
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
