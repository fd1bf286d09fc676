"""What `trl train` starts, as data (no processes here): the task config, the run folder, one command per node.

A task config (trl_tools/config/<task>.yaml) is a ROS 2 parameter file with one wildcard section per node and a
`trl_train` section for the launcher. The launcher resolves it (command-line overrides, run-folder paths, the
goal and keyframe files it writes) into <run>/params.yaml. Paths into the run folder (RUN_PATHS: run_dir,
goal_file, keyframes_file) are stored there relative to the run folder, so a run folder can be copied or moved
and resumed in its new place; at every start the launcher writes <run>/params.session.yaml, the same with those
paths made absolute against where the folder is now, and every node gets that as --params-file, the way
ros2 launch passes parameters. Namespaces: /trl/worker<w>/sim_node (one per A3C worker),
/trl/curriculum/sim_node (the curriculum's own driver), /trl/tendency_node, /trl/curriculum_node,
/trl/policy_node, /trl/recorder. With the policy node's a3c.envs_per_worker E > 1 (in the config, or
`trl train --envs-per-worker E`), each worker's sim node gets -p envs:=E and serves worker w's E lanes under
/trl/worker<w>/sim_node/env<k>; the curriculum's sim node keeps one environment.
"""
import copy
import dataclasses
import datetime
import pathlib
from typing import Dict, List, Optional

import yaml

LAUNCHER_KEYS = {'task', 'workers', 'variant', 'keyframes', 'record_topics', 'record_storage', 'max_minutes',
                 'eval_episodes', 'max_env_steps', 'until', 'drivers', 'goal', 'demonstrations', 'preset'}
# Named sets of node parameters laid over a task config (trl_train.preset, `trl train --preset`). 'paper': Alg. 2 as
# the paper writes it, whatever options the task's config chose: uniform random walks (walk_rule), SuccessRate
# over m whole episodes (candidate_max_steps 0: the task's limit), Eq. 4 in its own form (eq4_scaling), every
# extension from x_i (extension_walk), one candidate measured at a time (candidate_batch); it fits every task. A shipped config may hold other measured options;
# this one flag brings the paper's rule back.
PRESETS = {'paper': {'curriculum_node': {'walk_rule': 'uniform', 'candidate_max_steps': 0, 'eq4_scaling': 'paper',
                                         'extension_walk': 'restart', 'candidate_batch': 1}}}
RECORD_STORAGES = ('sqlite3', 'mcap')  # the recorder's (trl_tools.bags.STORAGES)
# who serves the drivers: 'sim' (the launcher starts a sim_node per worker and one for the curriculum) or
# 'external' (robot drivers, or simulators of your own, already running at the drivers' namespaces; the goal and
# keyframes come from files recorded on them: trl_train.goal, trl_train.keyframes)
DRIVERS = ('sim', 'external')
# the curriculum's variants (TRLConfig.variant), and the variants with no curriculum at all (no curriculum or
# tendency node): plain_a3c, every episode from the task start (the reference that shows why a curriculum is
# needed), and the learning-from-demonstration baselines of the paper's Fig. 6 (trl_learning.demonstrations):
# data_efficient (episodes start on the demonstration, Popov et al.) and pbrs_demo (potential-based shaping from
# it, Brys et al.), both given trl_train.demonstrations (state files, one trajectory each), and curiosity (A3C from
# the task start with ICM's intrinsic reward, Pathak et al.: the Table 2 baseline; trl_learning.curiosity)
NO_CURRICULUM = ('plain_a3c', 'data_efficient', 'pbrs_demo', 'curiosity')
DEMONSTRATION_VARIANTS = ('data_efficient', 'pbrs_demo')
RUN_VARIANTS = ('trl', 'rcg', 'plain') + NO_CURRICULUM
DEMONSTRATION_DIR = 'demonstrations'  # in the run folder: <k>.yaml, trajectory k (trl train writes them)
# when a run ends: 'curriculum' when the curriculum is done (then the final evaluation judges it), 'task_start'
# when the task-start curve (task_start_eval.csv) reaches the mastery threshold (plain_a3c always)
UNTIL = ('curriculum', 'task_start')
NODE_SECTIONS = ('sim_node', 'tendency_node', 'curriculum_node', 'policy_node')
# node parameters that name a place in the run folder: relative to it in params.yaml, absolute for the nodes
RUN_PATHS = {'tendency_node': ('run_dir',), 'curriculum_node': ('run_dir', 'goal_file', 'keyframes_file'),
             'policy_node': ('run_dir', 'demonstration_dir')}
SESSION_PARAMS = 'params.session.yaml'
# first and last line of params.yaml and launcher.yaml: a file without its last line was cut short
_HEADER = '# written by trl train; run-folder paths are relative to this folder (see trl_tools.launch_plan)\n'
_END = '# end of {name}\n'


def config_dir() -> pathlib.Path:
    """The installed share/trl_tools/config (a full install or our colcon workspace), else the source folder."""
    try:
        from ament_index_python.packages import get_package_share_directory
        path = pathlib.Path(get_package_share_directory('trl_tools')) / 'config'
        if path.is_dir():
            return path
    except Exception:  # not installed: running from the source tree
        pass
    return pathlib.Path(__file__).resolve().parents[1] / 'config'


def known_tasks() -> List[str]:
    return sorted(p.stem for p in config_dir().glob('*.yaml'))


def executable(package: str, name: str) -> str:
    """lib/<package>/<name> under the package's prefix: where `ros2 run package name` looks."""
    from ament_index_python.packages import get_package_prefix
    path = pathlib.Path(get_package_prefix(package)) / 'lib' / package / name
    if not path.is_file():
        raise FileNotFoundError(f'{path}: no such executable (is the workspace built? run ./scripts/setup.sh)')
    return str(path)


@dataclasses.dataclass
class TaskConfig:
    name: str
    launcher: Dict            # the trl_train section
    sections: Dict            # '/**/<node>' -> {'ros__parameters': {...}}

    def params(self, node: str) -> Dict:
        return self.sections.setdefault(f'/**/{node}', {'ros__parameters': {}})['ros__parameters']


def load_task_config(path) -> TaskConfig:
    path = pathlib.Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f'{path}: cannot read the task config: {exc}') from exc
    if not isinstance(data, dict) or not isinstance(data.get('trl_train'), dict):
        raise ValueError(f'{path}: a task config is a mapping with a trl_train section and node sections')
    launcher = dict(data.pop('trl_train'))
    unknown = set(launcher) - LAUNCHER_KEYS
    if unknown:
        raise ValueError(f'{path}: unknown trl_train keys {sorted(unknown)}; known: {sorted(LAUNCHER_KEYS)}')
    for key, section in data.items():
        if not isinstance(section, dict) or not isinstance(section.get('ros__parameters'), dict):
            raise ValueError(f'{path}: section {key!r} needs a ros__parameters mapping')
    if 'task' not in launcher:
        raise ValueError(f'{path}: trl_train.task is required')
    return TaskConfig(str(launcher['task']), launcher, data)


def task_config(task: str) -> TaskConfig:
    """A shipped config by task name, or a config file of your own by path (ending in .yaml)."""
    if task.endswith(('.yaml', '.yml')):
        if not pathlib.Path(task).is_file():
            raise ValueError(f'{task}: no such task config file')
        return load_task_config(task)
    path = config_dir() / f'{task}.yaml'
    if not path.is_file():
        raise ValueError(f"unknown task '{task}'; known tasks: {', '.join(known_tasks())}")
    return load_task_config(path)


def new_run_dir(root, task: str) -> pathlib.Path:
    stamp = datetime.datetime.now().strftime('%Y%m%d-%H%M%S')
    path = pathlib.Path(root) / f'{task}-{stamp}'
    n = 1
    while path.exists():
        n += 1
        path = pathlib.Path(root) / f'{task}-{stamp}-{n}'
    return path


@dataclasses.dataclass
class NodeLaunch:
    name: str                 # log name, unique in the run
    package: str
    executable: str
    namespace: str
    extra: List[str] = dataclasses.field(default_factory=list)  # more --ros-args

    def command(self, params_file: pathlib.Path) -> List[str]:
        return [executable(self.package, self.executable), '--ros-args', '-r', f'__ns:={self.namespace}',
                '--params-file', str(params_file), *self.extra]


def envs_per_worker(cfg: TaskConfig) -> int:
    """The policy node's a3c.envs_per_worker E (1 when the config leaves it out): how many environments each
    worker's sim node hosts. ValueError naming it when it is not an integer >= 1."""
    policy = cfg.sections.get('/**/policy_node', {}).get('ros__parameters', {})
    value = (policy.get('a3c') or {}).get('envs_per_worker', 1)
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError(f'a3c.envs_per_worker = {value!r} (policy_node): must be an integer >= 1')
    return value


def external(cfg: TaskConfig) -> bool:
    return cfg.launcher.get('drivers', 'sim') == 'external'


def driver_prefixes(cfg: TaskConfig) -> List[str]:
    """Every driver the run's nodes will call: each lane's (the policy node's sim_node_format) and the
    curriculum's (its `driver`), as the nodes resolve them."""
    from trl_learning.endpoints import Endpoints
    from trl_learning.curriculum_config import CurriculumNodeConfig
    policy = cfg.params('policy_node')
    ends = Endpoints(sim_node_format=policy.get('sim_node_format', Endpoints.sim_node_format),
                     envs_per_worker=envs_per_worker(cfg))
    lanes = [ends.driver(lane) for lane in range(int(cfg.launcher.get('workers', 2)) * envs_per_worker(cfg))]
    out = list(dict.fromkeys(lanes))
    if uses_curriculum(cfg):
        out.append(str(cfg.params('curriculum_node').get('driver', CurriculumNodeConfig.driver)).rstrip('/'))
    return out


def uses_curriculum(cfg: TaskConfig) -> bool:
    return cfg.launcher.get('variant', 'trl') not in NO_CURRICULUM


def absolute_paths(files: List[str]) -> List[str]:
    """--demonstrations as trl_train.demonstrations keeps them: absolute, so a resume compares like with like."""
    return [str(pathlib.Path(f).resolve()) for f in files]


def demonstration_files(cfg: TaskConfig) -> List[str]:
    """trl_train.demonstrations as a list of paths (a single path is a list of one); ValueError for anything
    else, or none for a variant that needs them."""
    given = cfg.launcher.get('demonstrations') or []
    files = [given] if isinstance(given, str) else given
    if not isinstance(files, list) or not all(isinstance(f, str) and f for f in files):
        raise ValueError(f'trl_train.demonstrations = {given!r}: a state file, or a list of them (one trajectory each)')
    variant = cfg.launcher.get('variant', 'trl')
    if files and variant not in DEMONSTRATION_VARIANTS:
        raise ValueError(f"trl_train.demonstrations: --variant {variant} uses none (only "
                         f"{' and '.join(DEMONSTRATION_VARIANTS)} do)")
    if variant in DEMONSTRATION_VARIANTS and not files:
        raise ValueError(f'--variant {variant}: needs a demonstration: --demonstrations FILE [FILE ...] or '
                         f'trl_train.demonstrations (state files, one trajectory each; trl_sim.maze.demonstration '
                         f'makes a maze\'s)')
    return list(files)


def until(cfg: TaskConfig) -> str:
    return 'task_start' if not uses_curriculum(cfg) else str(cfg.launcher.get('until', 'curriculum'))


def set_record(cfg: TaskConfig, record: bool, storage: Optional[str] = None) -> None:
    """--record [--storage S]: whether this start records its bag, and in which storage (trl_train.record_storage
    of the config, else sqlite3). ValueError for a storage the recorder does not write, or --storage alone."""
    if storage is not None:
        if not record:
            raise ValueError(f'--storage {storage}: only with --record (the storage of the bag it records)')
        cfg.launcher['record_storage'] = storage
    chosen = cfg.launcher.get('record_storage', 'sqlite3')
    if chosen not in RECORD_STORAGES:
        raise ValueError(f"--storage {chosen}: one of {', '.join(RECORD_STORAGES)}")
    cfg.launcher['record'] = bool(record)


def resolve(cfg: TaskConfig, run_dir: pathlib.Path, workers: Optional[int] = None,
            variant: Optional[str] = None, record: bool = False,
            envs: Optional[int] = None, max_env_steps: Optional[int] = None,
            until_: Optional[str] = None, drivers: Optional[str] = None,
            storage: Optional[str] = None, demonstrations: Optional[List[str]] = None,
            preset: Optional[str] = None) -> TaskConfig:
    """A copy with the command-line overrides and the run folder's paths filled in, relative to the run folder
    (`run_dir` is where it will be; session_config makes them absolute for the nodes). `envs`: the policy node's
    a3c.envs_per_worker (--envs-per-worker); `max_env_steps`: the budget (--budget-steps, 0 = none); `until_`:
    when the run ends (UNTIL); `demonstrations`: trl_train.demonstrations (--demonstrations); `preset`: one of
    PRESETS (--preset; else the config's trl_train.preset, if any)."""
    out = copy.deepcopy(cfg)
    preset = preset if preset is not None else out.launcher.get('preset')
    if preset:
        if preset not in PRESETS:
            raise ValueError(f'--preset {preset}: one of {", ".join(PRESETS)}')
        for node, values in PRESETS[preset].items():
            out.params(node).update(copy.deepcopy(values))
        out.launcher['preset'] = preset
    if demonstrations is not None:
        out.launcher['demonstrations'] = absolute_paths(demonstrations)
    if drivers is not None:
        out.launcher['drivers'] = drivers
    if out.launcher.get('drivers', 'sim') not in DRIVERS:
        raise ValueError(f"--drivers {out.launcher.get('drivers')}: one of {', '.join(DRIVERS)}")
    if external(out):
        if not out.launcher.get('goal'):
            raise ValueError('--drivers external: the config needs trl_train.goal, a goal file recorded on the '
                             'driver (trl driver record-goal NAMESPACE FILE)')
        if out.launcher.get('keyframes') == 'shipped':
            raise ValueError("--drivers external: keyframes 'shipped' are a trl_sim task's; give a keyframe "
                             'file recorded on the driver (trl driver record-keyframe)')
    if max_env_steps is not None:
        out.launcher['max_env_steps'] = max_env_steps
    if until_ is not None:
        out.launcher['until'] = until_
    budget = out.launcher.get('max_env_steps', 0)
    if isinstance(budget, bool) or not isinstance(budget, int) or budget < 0:
        raise ValueError(f'--budget-steps {budget}: must be an integer >= 0 (0 = no budget)')
    if out.launcher.get('until', 'curriculum') not in UNTIL:
        raise ValueError(f"--until {out.launcher.get('until')}: one of {', '.join(UNTIL)}")
    if envs is not None:
        if isinstance(envs, bool) or not isinstance(envs, int) or envs < 1:
            raise ValueError(f'--envs-per-worker {envs}: must be >= 1')
        out.params('policy_node').setdefault('a3c', {})['envs_per_worker'] = envs
    envs_per_worker(out)
    if 'envs' in out.params('sim_node'):
        raise ValueError("/**/sim_node: envs is set by the launcher (a3c.envs_per_worker of the policy_node, or "
                         "--envs-per-worker), not in the config")
    if workers is not None:
        out.launcher['workers'] = workers
    if variant is not None:
        out.launcher['variant'] = variant
    set_record(out, record, storage)
    w, v = int(out.launcher.get('workers', 2)), str(out.launcher.get('variant', 'trl'))
    if w < 1:
        raise ValueError(f'--workers {w}: must be >= 1')
    if v not in RUN_VARIANTS:
        raise ValueError(f"--variant {v}: one of {', '.join(RUN_VARIANTS)}")
    # run-folder paths relative to the run folder (params.yaml stays valid when the folder moves)
    out.params('tendency_node')['run_dir'] = '.'
    curriculum = out.params('curriculum_node')
    curriculum.update(run_dir='.', variant=v, goal_file='goal.yaml')
    if out.launcher.get('keyframes'):
        curriculum['keyframes_file'] = 'keyframes.yaml'
    policy = out.params('policy_node')
    policy.update(run_dir='.', variant='plain' if v in NO_CURRICULUM else v, max_env_steps=budget)
    if v in NO_CURRICULUM:
        policy['curriculum'] = ''  # every episode from the task start (or the demonstration's states)
        curriculum['variant'] = 'plain'  # (not started; kept valid so the file still reads as a ROS param file)
    if v == 'curiosity':
        policy.setdefault('a3c', {})['curiosity'] = True
    if demonstration_files(out):
        policy.update(baseline=v, demonstration_dir=DEMONSTRATION_DIR)
    policy.setdefault('a3c', {})['workers'] = w
    return out


def session_config(cfg: TaskConfig, run_dir: pathlib.Path) -> TaskConfig:
    """A copy with every relative RUN_PATHS value made absolute against the run folder where it is now ('' stays
    '': no file). What the nodes of this session get."""
    out = copy.deepcopy(cfg)
    base = pathlib.Path(run_dir).resolve()
    for node, keys in RUN_PATHS.items():
        section = out.sections.get(f'/**/{node}', {}).get('ros__parameters', {})
        for key in keys:
            value = section.get(key)
            if isinstance(value, str) and value and not pathlib.Path(value).is_absolute():
                section[key] = str((base / value).resolve())
    return out


def _relative_to_run(cfg: TaskConfig) -> None:
    """Runs made before run folders were relocatable hold absolute paths: those inside the run folder they were
    made in (the policy node's run_dir) become relative, as in a run made now."""
    old = cfg.sections.get('/**/policy_node', {}).get('ros__parameters', {}).get('run_dir')
    if not isinstance(old, str) or not pathlib.Path(old).is_absolute():
        return
    old = pathlib.Path(old)
    for node, keys in RUN_PATHS.items():
        section = cfg.sections.get(f'/**/{node}', {}).get('ros__parameters', {})
        for key in keys:
            value = section.get(key)
            if isinstance(value, str) and pathlib.Path(value).is_absolute():
                try:
                    section[key] = str(pathlib.Path(value).relative_to(old))
                except ValueError:
                    pass  # a file outside the run folder (a config of your own): it stays where it is


def _dump(data) -> str:
    """YAML in the order given, a value on one line however long (a path is easier to read and grep unfolded)."""
    return yaml.safe_dump(data, sort_keys=False, width=1 << 20)


def _atomic_text(path: pathlib.Path, text: str) -> pathlib.Path:
    from trl_learning.checkpoint import atomic_text_save
    return atomic_text_save(text, path)  # a full disk: NoSpaceError naming the file, the old file left whole


def write_params(cfg: TaskConfig, path: pathlib.Path) -> pathlib.Path:
    """<run>/params.yaml: the node sections (what the nodes get, run-folder paths relative) and the launcher
    section as a `trl_train` copy in launcher.yaml, so a resumed run starts exactly the same suite. Each file
    starts with _HEADER and ends with its _END line, so a copy cut short shows."""
    path.parent.mkdir(parents=True, exist_ok=True)
    launcher = path.parent / 'launcher.yaml'
    _atomic_text(path, _HEADER + _dump(cfg.sections) + _END.format(name=path.name))
    _atomic_text(launcher, _HEADER + _dump({'trl_train': cfg.launcher}) + _END.format(name=launcher.name))
    return path


def write_session_params(cfg: TaskConfig, run_dir: pathlib.Path) -> pathlib.Path:
    """<run>/params.session.yaml for this start: params.yaml with absolute run-folder paths (session_config).
    Rewritten at every start, so it always names the folder where the run is now; returns its absolute path."""
    path = pathlib.Path(run_dir).resolve() / SESSION_PARAMS
    text = ('# written by trl train at the start of this session from params.yaml (edit that one): run-folder '
            'paths made absolute\n' + _dump(session_config(cfg, run_dir).sections))
    return _atomic_text(path, text)


def _load_marked(path: pathlib.Path):
    """YAML of a file written by write_params; ValueError naming the file when it is missing, cut short or not
    YAML. (Files of older runs have no header: they are taken as they are.)"""
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ValueError(f'{path}: missing; is {path.parent} a trl train run folder?') from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f'{path}: unreadable ({exc})') from exc
    if text.startswith(_HEADER) and not text.endswith(_END.format(name=path.name)):
        raise ValueError(f'{path}: truncated (its last line, {_END.format(name=path.name).strip()!r}, is missing)')
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ValueError(f'{path}: corrupt YAML ({str(exc).splitlines()[0]})') from exc


def _first_missing_value(tree, where=''):
    """The name of the first parameter without a value (`key:` with nothing after it), or None."""
    if tree is None:
        return where
    if isinstance(tree, dict):
        for key, value in tree.items():
            found = _first_missing_value(value, f'{where}.{key}' if where else str(key))
            if found is not None:
                return found
    return None


def read_run_config(run_dir: pathlib.Path) -> TaskConfig:
    """The config of an existing run (for --resume and trl eval), run-folder paths relative; names the file
    that is wrong: missing, cut short, not YAML, or without what the launcher needs from it."""
    params, launcher = run_dir / 'params.yaml', run_dir / 'launcher.yaml'
    for path in (params, launcher):
        if not path.is_file():
            raise ValueError(f'{path}: missing; is {run_dir} a trl train run folder?')
    sections, launch = _load_marked(params), _load_marked(launcher)
    if not isinstance(sections, dict) or not all(isinstance(s, dict) and isinstance(s.get('ros__parameters'), dict)
                                                 for s in sections.values()):
        raise ValueError(f'{params}: corrupt (not a ROS 2 parameter file)')
    if not isinstance(launch, dict) or not isinstance(launch.get('trl_train'), dict):
        raise ValueError(f'{launcher}: corrupt (no trl_train section)')
    trl_train = launch['trl_train']
    workers, variant = trl_train.get('workers', 2), trl_train.get('variant', 'trl')
    if not isinstance(trl_train.get('task'), str) or isinstance(workers, bool) or not isinstance(workers, int) \
            or workers < 1 or variant not in RUN_VARIANTS:
        raise ValueError(f'{launcher}: corrupt (task {trl_train.get("task")!r}, workers {workers!r}, variant '
                         f'{variant!r})')
    missing = _first_missing_value(sections)
    if missing is not None:
        raise ValueError(f'{params}: corrupt (parameter {missing} has no value)')
    needed = {'sim_node': (), 'curriculum_node': ('run_dir', 'goal_file'), 'policy_node': ('run_dir',)}
    if variant in NO_CURRICULUM:
        del needed['curriculum_node']
    if trl_train.get('drivers', 'sim') == 'external':
        del needed['sim_node']  # no sim node: the drivers are the integrator's
    if variant == 'trl':
        needed['tendency_node'] = ('run_dir',)
    for node, keys in needed.items():
        section = sections.get(f'/**/{node}')
        if section is None:
            raise ValueError(f'{params}: corrupt (no /**/{node} section)')
        for key in keys:
            if not isinstance(section['ros__parameters'].get(key), str):
                raise ValueError(f'{params}: corrupt (no {key} in /**/{node})')
    cfg = TaskConfig(trl_train['task'], trl_train, sections)
    try:
        envs_per_worker(cfg)
    except ValueError as exc:
        raise ValueError(f'{params}: corrupt ({exc})') from None
    _relative_to_run(cfg)
    return cfg


def plan(cfg: TaskConfig, eval_only: bool = False) -> List[NodeLaunch]:
    """Nodes in start order (drivers first); they are stopped in reverse order, the policy first."""
    workers, envs = int(cfg.launcher.get('workers', 2)), envs_per_worker(cfg)
    # worker w's lanes: its sim node's environments (trl_learning.endpoints); E = 1 is the command of old
    extra = ['-p', f'envs:={envs}'] if envs > 1 else []
    # one /clock and one TF tree per graph: worker 0's sim node's (each sim node counts its own steps)
    quiet = ['-p', 'clock:=false', '-p', 'tf:=false']
    nodes = [NodeLaunch(f'sim_worker{w}', 'trl_sim', 'sim_node', f'/trl/worker{w}', extra + (quiet if w else []))
             for w in range(workers)] if not external(cfg) else []
    if eval_only:
        return nodes[:1]
    if uses_curriculum(cfg) and not external(cfg):
        nodes.append(NodeLaunch('sim_curriculum', 'trl_sim', 'sim_node', '/trl/curriculum', list(quiet)))
    if cfg.launcher.get('variant', 'trl') == 'trl':
        nodes.append(NodeLaunch('tendency_node', 'trl_learning', 'tendency_node', '/trl'))
    if uses_curriculum(cfg):
        nodes.append(NodeLaunch('curriculum_node', 'trl_learning', 'curriculum_node', '/trl'))
    if cfg.launcher.get('record'):
        topics = [str(t) for t in cfg.launcher.get('record_topics') or []]
        # the bag folder: the launcher sets launcher['bag'] to an absolute path in the run folder (bag, bag-2 ...)
        nodes.append(NodeLaunch('recorder', 'trl_tools', 'recorder', '/trl',
                                ['-p', f'topics:={yaml.safe_dump(topics, default_flow_style=True).strip()}',
                                 '-p', f'output:={cfg.launcher.get("bag", "bag")}',
                                 '-p', f'storage:={cfg.launcher.get("record_storage", "sqlite3")}']))
    nodes.append(NodeLaunch('policy_node', 'trl_learning', 'policy_node', '/trl'))
    return nodes
