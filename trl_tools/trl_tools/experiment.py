"""`trl experiment NAME`: one of the paper's experiments as a set of `trl train` runs through the node suite, and
its report (trl_tools.experiment_report).

    trl experiment ablation [--seeds 3] [--tasks maze40] [--budget-steps 700000] [--variants trl rcg]
    trl experiment --resume results/ablation

results/<name>/ holds experiment.json (the plan: tasks, variants, seeds, budget; a resume keeps it),
base/<task>.yaml (each task's spec as the experiment first ran it: a resume makes its runs from it, not from a
shipped config changed since), configs/<run>.yaml (each run's task config: that spec with the variant's and the
seed's overrides, what `trl train` was given), one run folder per run (<task>-<variant>-seed<k>, a `trl train`
run folder plus experiment_run.json: its exit code and wall time), runs.csv (one row per finished run, made from
its folder alone: experiment_report.run_row), summary.md and the figures.

Every run ends when its task-start curve (task_start_eval.csv) reaches the mastery threshold or when the step
budget is spent (`trl train --until task_start --budget-steps S`); a curriculum that is done before then keeps
training from the task start. The final evaluation from the task start gives final_success.
An interrupted experiment resumes with --resume: finished runs (a row in runs.csv) are kept, an unfinished run's
folder is started again from scratch (its partial curve would not be comparable). --resume with --seeds N or
--variants V adds runs to the plan (its tasks and budget stay).
"""
import copy
import dataclasses
import json
import pathlib
import shutil
import sys
import time
from typing import Callable, Dict, List, Optional

import yaml

from trl_tools import launch_plan
from trl_tools.experiment_catalog import EXPERIMENTS, PATH_KEYFRAMES, Experiment, Variant, run_name, task_name


RESULTS_ROOT = 'results'
SEED_PARAMS = {'policy_node': ('a3c', 'seed'), 'curriculum_node': (None, 'seed'), 'tendency_node': (None, 'seed')}


@dataclasses.dataclass
class Plan:
    experiment: str
    tasks: List[str]
    variants: List[str]
    seeds: List[int]
    budget_steps: int
    workers: Optional[int] = None
    envs_per_worker: Optional[int] = None
    max_minutes: Optional[float] = None
    # how its runs run (trl_tools.embedded.ENGINES): a new experiment's default is the embedded engine; a plan
    # written before plans named it ran through the suite
    engine: str = 'suite'

    def runs(self):
        for task in self.tasks:
            for variant in self.variants:
                for seed in self.seeds:
                    yield task, variant, seed


def minimum_budget(task: str) -> int:
    """The smallest step budget that evaluates from the task start at least once: the task's eval_every_steps."""
    cfg = launch_plan.task_config(task)
    from trl_learning.policy_config import PolicyNodeConfig
    every = cfg.typed(PolicyNodeConfig, 'policy_node').eval_every_steps
    if every < 1:
        raise ValueError(f'task {task}: eval_every_steps = {every} (off); an experiment needs the task-start curve')
    return every


def make_plan(name: str, seeds: Optional[int] = None, tasks: Optional[List[str]] = None,
              budget_steps: Optional[int] = None, variants: Optional[List[str]] = None, workers=None,
              envs=None, max_minutes=None) -> Plan:
    """The plan of a new experiment; ValueError (one line) for an unknown experiment, task or variant, a seed
    count below 1, or a budget too small to evaluate once (naming the minimum)."""
    if name not in EXPERIMENTS:
        raise ValueError(f"unknown experiment '{name}'; known: {', '.join(EXPERIMENTS)}")
    exp = EXPERIMENTS[name]
    tasks = list(tasks or exp.tasks)
    for task in tasks:
        launch_plan.task_config(task)  # an unknown task lists the known ones
    names = list(variants or [v.name for v in exp.variants])
    for v in names:
        exp.variant(v)
    n = exp.seeds if seeds is None else seeds
    if n < 1:
        raise ValueError(f'--seeds {n}: must be >= 1')
    if exp.transfer and any(task_name(t) not in exp.tasks for t in tasks):
        raise ValueError(f'experiment {name} trains on {", ".join(exp.tasks)} only (its policies are evaluated '
                         f'on {", ".join(exp.transfer)} too); --tasks {" ".join(tasks)}')
    budget = exp.budget_steps if budget_steps is None else budget_steps
    for task in tasks:
        least = minimum_budget(task)
        if budget < least:
            raise ValueError(f'--budget-steps {budget}: too small to evaluate from the task start even once on '
                             f'{task}; the minimum is {least} (its eval_every_steps)')
    return Plan(name, tasks, names, list(range(n)), budget, workers, envs, max_minutes)


BASE_DIR = 'base'  # in the results folder: <task>.yaml, each task's spec as the experiment began


def base_spec(task: str, results: pathlib.Path) -> launch_plan.RunSpec:
    """The task's spec as it was when the experiment first ran it (results/base/<task>.yaml, written then): a
    resume makes its remaining runs from the same options as the finished ones, whatever the shipped config has
    become since."""
    path = results / BASE_DIR / f'{task_name(task)}.yaml'
    if not path.is_file():
        from trl_learning.checkpoint import atomic_text_save
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_text_save(yaml.safe_dump(launch_plan.task_config(task).to_mapping(), sort_keys=False,
                                        width=1 << 20), path)
    return launch_plan.load_task_config(path)


def run_config(plan: Plan, task: str, variant: Variant, seed: int, results: pathlib.Path) -> Dict:
    """The run's task config (a mapping, as the YAML file holds it): the task's spec (base_spec) with the
    variant's launcher fields replaced (its keyframes and demonstrations made into the experiment's files), the
    variant's node parameters, the seed in every node that draws, the step budget, and `until: task_start`."""
    base = base_spec(task, results)
    launch = dict(variant.launcher, until='task_start', max_env_steps=plan.budget_steps)
    files = {'experiment': keyframe_set_file, 'misleading': misleading_keyframes_file,
             'detour': detour_keyframes_file}
    if launch.get('keyframes') in files:
        launch['keyframes'] = str(files[launch['keyframes']](task, results).resolve())
    if launch.get('demonstrations') in ('experiment', 'detour'):
        detour = launch['demonstrations'] == 'detour'
        launch['demonstrations'] = [str(demonstration_file(task, results, detour).resolve())]
    if plan.max_minutes is not None:
        launch['max_minutes'] = plan.max_minutes
    out = base.replace(**launch)
    for node, values in variant.params.items():
        out.params(node).update(copy.deepcopy(values))
    for node, (group, key) in SEED_PARAMS.items():
        target = out.params(node).setdefault(group, {}) if group else out.params(node)
        target[key] = seed
    return out.to_mapping()


def _experiment_keyframes(maze) -> list:
    """The keyframes experiment's set for a maze: its shipped keyframes where its layout ships them (maze100),
    else PATH_KEYFRAMES along its shortest path."""
    from trl_sim.maze import keyframes_file, path_keyframes, shipped_layout
    from trl_sim.tasks import shipped_keyframes
    if shipped_layout(maze.n) is not None and keyframes_file(maze.n).exists():
        return list(shipped_keyframes(maze))
    return path_keyframes(maze, PATH_KEYFRAMES)


def _keyframes_file(task: str, results: pathlib.Path, misleading: bool) -> pathlib.Path:
    from trl_common.state_files import save_states
    from trl_sim.maze import Maze, misleading_keyframes
    from trl_tools.train import _make_task
    path = results / f'keyframes-{task_name(task)}{"-misleading" if misleading else ""}.yaml'
    if not path.exists():
        maze = _make_task(launch_plan.task_config(task))
        if not isinstance(maze, Maze):
            raise ValueError(f"task {task}: the keyframes experiment's sets are made for mazes only")
        named = _experiment_keyframes(maze)
        comment = f'keyframes of {maze.name}: ' + ', '.join(n for n, _ in named)
        if misleading:
            extra = misleading_keyframes(maze, max(2, (len(named) + 1) // 2))
            named, comment = named + extra, f'{comment}, then {len(extra)} misleading (dead ends)'
        path.parent.mkdir(parents=True, exist_ok=True)
        save_states(path, named, comment=comment)
    return path


def keyframe_set_file(task: str, results: pathlib.Path) -> pathlib.Path:
    """results/<name>/keyframes-<task>.yaml: the keyframes experiment's set of a maze (_experiment_keyframes),
    written once, so that what the runs used stays in the results."""
    return _keyframes_file(task, results, misleading=False)


def misleading_keyframes_file(task: str, results: pathlib.Path) -> pathlib.Path:
    """results/<name>/keyframes-<task>-misleading.yaml: that set with half as many misleading keyframes (at least
    2) mixed in (trl_sim.maze.misleading_keyframes; mazes only)."""
    return _keyframes_file(task, results, misleading=True)


def _maze_of(task: str, what: str):
    from trl_sim.maze import Maze
    from trl_tools.train import _make_task
    maze = _make_task(launch_plan.task_config(task))
    if not isinstance(maze, Maze):
        raise ValueError(f"task {task}: the {what} are made for mazes only")
    return maze


def _detour_cells(maze, keyframes: list) -> list:
    """The unreasonable demonstration's detour cells: as many as the misleading keyframes experiment mixes in
    (half the set, at least 2), dead ends a walk reaches before the exit."""
    from trl_sim.maze import misleading_keyframes
    return misleading_keyframes(maze, max(2, (len(keyframes) + 1) // 2), before_exit=True)


def demonstration_file(task: str, results: pathlib.Path, detour: bool) -> pathlib.Path:
    """results/<name>/demonstration-<task>[-detour].yaml, written once: the reasonable demonstration (the
    shortest path, every cell) or the unreasonable one (with a side trip to each of _detour_cells)."""
    from trl_common.state_files import save_states
    from trl_sim.maze import demonstration
    path = results / f'demonstration-{task_name(task)}{"-detour" if detour else ""}.yaml'
    if not path.exists():
        maze = _maze_of(task, 'demonstrations')
        cells = [[int(v) for v in s.extra_values[:2]] for _, s in _detour_cells(maze, _experiment_keyframes(maze))] \
            if detour else []
        named = demonstration(maze, cells)
        what = f'with side trips to {cells}' if detour else 'the shortest path'
        save_states(path, named, comment=f'a demonstration of {maze.name}: {what}, {len(named)} states in order')
    return path


def detour_keyframes_file(task: str, results: pathlib.Path) -> pathlib.Path:
    """results/<name>/keyframes-<task>-detour.yaml: the keyframes experiment's set plus the unreasonable
    demonstration's detour cells (so TRL's unreasonable keyframes are states of the baselines' unreasonable
    demonstration)."""
    from trl_common.state_files import save_states
    path = results / f'keyframes-{task_name(task)}-detour.yaml'
    if not path.exists():
        maze = _maze_of(task, 'keyframes')
        named = _experiment_keyframes(maze)
        extra = _detour_cells(maze, named)
        save_states(path, named + extra, comment=f'keyframes of {maze.name}: ' + ', '.join(n for n, _ in named)
                    + f', then {len(extra)} detour cells of the unreasonable demonstration')
    return path


def _write_json(path: pathlib.Path, data) -> None:
    from trl_learning.checkpoint import atomic_text_save
    atomic_text_save(json.dumps(data, indent=2) + '\n', path)


def read_plan(results: pathlib.Path) -> Plan:
    path = results / 'experiment.json'
    try:
        return Plan(**json.loads(path.read_text()))
    except FileNotFoundError:
        raise ValueError(f'{path}: missing; is {results} a trl experiment folder?') from None
    except (OSError, ValueError, TypeError) as exc:
        raise ValueError(f'{path}: corrupt ({exc})') from exc


def extend_plan(plan: Plan, seeds: Optional[int], variants: Optional[List[str]],
                max_minutes: Optional[float] = None) -> Plan:
    """A resumed plan with more seeds (--seeds N: seeds 0 .. N-1, never fewer than it has) or more variants
    (--variants: added after its own, in the order given); the runs it has are kept. `max_minutes` replaces the
    time cap of the runs still to make: the step budget is what runs compare by, and a slower machine needs a
    longer cap for it to stay the step budget that ends a run (each run's config keeps the cap it ran with)."""
    exp = EXPERIMENTS[plan.experiment]
    for v in variants or []:
        exp.variant(v)
    if seeds is not None and seeds < len(plan.seeds):
        raise ValueError(f'--seeds {seeds}: the experiment has {len(plan.seeds)} already; a resume only adds')
    if max_minutes is not None and not max_minutes > 0:
        raise ValueError(f'--max-minutes {max_minutes}: must be > 0')
    return dataclasses.replace(plan, variants=list(dict.fromkeys(plan.variants + list(variants or []))),
                               seeds=list(range(max(len(plan.seeds), seeds or 0))),
                               max_minutes=plan.max_minutes if max_minutes is None else float(max_minutes))


def transfer_evaluations(exp: Experiment, run_dir: pathlib.Path, eval_fn: Callable, say=print,
                         engine: str = 'suite') -> int:
    """The run's policy on each of the experiment's transfer tasks (eval-<task>.json), those it lacks. Returns
    130 on Ctrl-C; a failed evaluation is said and left out (the report shows it missing)."""
    from trl_tools.run_end import eval_file
    for other in exp.transfer:
        if (run_dir / eval_file(other)).is_file():
            continue
        if not (run_dir / 'policy.pt').is_file():
            say(f'trl experiment: {run_dir.name}: no policy.pt, not evaluated on {other}')
            continue
        say(f'trl experiment: {run_dir.name}: evaluating its policy on {other}')
        try:
            code = eval_fn(str(run_dir), None, other, engine)
        except KeyboardInterrupt:
            return 130
        if code == 130:  # stopped by Ctrl-C (the embedded engine's evaluation says so by its exit code)
            return 130
        if code != 0:
            say(f'trl experiment: {run_dir.name}: the evaluation on {other} failed (exit {code}); left out')
    return 0


def run(plan: Plan, results: pathlib.Path, train_fn: Optional[Callable] = None, say=print,
        eval_fn: Optional[Callable] = None) -> int:
    """Every run of the plan not yet in runs.csv, then the report. Returns 0 when all runs ran (mastered or not:
    the table says), 2 for a run refused as bad input, 130 on Ctrl-C (resume later). An experiment with transfer
    tasks evaluates each run's policy on them before the run counts as finished (`eval_fn`: train.evaluate), and
    a resume makes those a finished run lacks (one that failed). A run folder with experiment_run.json (trained,
    the exit code written) but no row yet is not trained again: its row is made from it."""
    from trl_tools import experiment_report as report
    from trl_tools import train
    train_fn = train_fn or train.train
    eval_fn = eval_fn or train.evaluate
    exp = EXPERIMENTS[plan.experiment]
    results.mkdir(parents=True, exist_ok=True)
    _write_json(results / 'experiment.json', dataclasses.asdict(plan))
    done = {(r['task'], r['variant'], int(r['seed'])) for r in report.read_runs(results)}
    for i, (task, variant, seed) in enumerate(plan.runs()):
        name = run_name(task, variant, seed)
        run_dir = results / name
        if (task_name(task), variant, seed) in done:
            say(f'trl experiment: {name}: finished already (runs.csv), kept')
            if transfer_evaluations(exp, run_dir, eval_fn, say, plan.engine):  # one that failed before: again
                say(f'trl experiment: stopped in {name}\'s evaluations (resume with --resume {results})')
                return 130
            continue
        trained = (run_dir / 'experiment_run.json').is_file()  # trained, stopped in its transfer evaluations
        if run_dir.exists() and not trained:
            say(f'trl experiment: {name}: unfinished, started again')
            shutil.rmtree(run_dir)
        if not trained:
            config = results / 'configs' / f'{name}.yaml'
            config.parent.mkdir(parents=True, exist_ok=True)
            config.write_text(yaml.safe_dump(run_config(plan, task, exp.variant(variant), seed, results),
                                             sort_keys=False, width=1 << 20))
            say(f'trl experiment: run {i + 1} of {len(list(plan.runs()))}: {name}')
            t0 = time.monotonic()
            code = train_fn(str(config), workers=plan.workers, envs=plan.envs_per_worker, run_dir=str(run_dir),
                            engine=plan.engine)
            if code in (2, 130):
                say(f'trl experiment: {name}: trl train exited {code}; stopped (resume with --resume {results})')
                return code
            _write_json(run_dir / 'experiment_run.json', {'exit_code': code, 'wall_s': round(time.monotonic() - t0, 1),
                                                          'experiment': plan.experiment, 'task': task_name(task),
                                                          'variant': variant, 'seed': seed, 'engine': plan.engine})
        code = transfer_evaluations(exp, run_dir, eval_fn, say, plan.engine)
        if code:
            say(f'trl experiment: {name}: stopped in its evaluations (resume with --resume {results}: they are '
                f'made again, the training is kept)')
            return code
        report.append_run(results, report.run_row(run_dir))
    for path in report.write_report(results):
        say(f'trl experiment: wrote {path}')
    return 0


def experiment(name: Optional[str], seeds=None, tasks=None, budget_steps=None, variants=None, resume=None,
               workers=None, envs=None, max_minutes=None, results_root=RESULTS_ROOT, engine=None) -> int:
    """The CLI's entry: a new experiment in results/<name>, or the resume of one (its plan kept). `engine`: a new
    experiment's (default embedded); a resumed one keeps its plan's unless given."""
    from trl_tools.embedded import check_engine
    try:
        if engine is not None:
            check_engine(engine)
        if resume:
            results = pathlib.Path(resume)
            plan = read_plan(results)
            if name and name != plan.experiment:
                raise ValueError(f'--resume {results}: that is experiment {plan.experiment}, not {name}')
            if tasks is not None or budget_steps is not None or workers is not None or envs is not None:
                raise ValueError(f'--resume {results}: a resumed experiment keeps its tasks, budget, workers and '
                                 f'environments per worker (experiment.json); runs with others would not be '
                                 f'comparable (--max-minutes may change: the time cap of the runs still to make)')
            plan = extend_plan(plan, seeds, variants, max_minutes)
            if engine is not None:  # the engine changes the speed, not the run: runs stay comparable
                plan = dataclasses.replace(plan, engine=engine)
        else:
            if not name:
                raise ValueError(f"which experiment? one of {', '.join(EXPERIMENTS)}")
            plan = make_plan(name, seeds, tasks, budget_steps, variants, workers, envs, max_minutes)
            plan = dataclasses.replace(plan, engine=engine or 'embedded')
            results = pathlib.Path(results_root) / name
            if (results / 'experiment.json').exists():
                raise ValueError(f'{results}: holds an experiment already; --resume {results} goes on with it, or '
                                 f'move it away')
    except ValueError as exc:
        print(f'trl experiment: {exc}', file=sys.stderr)
        return 2
    return run(plan, results)
