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
from typing import List, Optional

import yaml

from trl_tools import run_spec
from trl_tools.run_spec import (DEMONSTRATION_VARIANTS, DRIVERS, NO_CURRICULUM, NODE_SECTIONS, PRESETS,  # noqa: F401
                                RECORD_STORAGES, RUN_VARIANTS, UNTIL, LaunchSpec, RunSpec, check_sections,
                                upgrade_sections)

DEMONSTRATION_DIR = 'demonstrations'  # in the run folder: <k>.yaml, trajectory k (trl train writes them)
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


def load_task_config(path) -> RunSpec:
    path = pathlib.Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f'{path}: cannot read the task config: {exc}') from exc
    if not isinstance(data, dict) or not isinstance(data.get('trl_train'), dict):
        raise ValueError(f'{path}: a task config is a mapping with a trl_train section and node sections')
    launch = LaunchSpec.from_mapping(data.pop('trl_train'), str(path))
    for key, section in data.items():
        if not isinstance(section, dict) or not isinstance(section.get('ros__parameters'), dict):
            raise ValueError(f'{path}: section {key!r} needs a ros__parameters mapping')
    if not launch.task:
        raise ValueError(f'{path}: trl_train.task is required')
    check_sections(data, str(path))
    return RunSpec(launch, data)


def task_config(task: str) -> RunSpec:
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


def envs_per_worker(cfg: RunSpec) -> int:
    """The policy node's a3c.envs_per_worker E (1 when the config leaves it out): how many environments each
    worker's sim node hosts. ValueError naming it when it is not an integer >= 1."""
    policy = cfg.sections.get('/**/policy_node', {}).get('ros__parameters', {})
    value = (policy.get('a3c') or {}).get('envs_per_worker', 1)
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError(f'a3c.envs_per_worker = {value!r} (policy_node): must be an integer >= 1')
    return value


def external(cfg: RunSpec) -> bool:
    return cfg.launch.external


def driver_prefixes(cfg: RunSpec) -> List[str]:
    """Every driver the run's nodes will call: each lane's (the policy node's sim_node_format) and the
    curriculum's (its `driver`), as the nodes resolve them."""
    from trl_learning.endpoints import Endpoints
    from trl_learning.curriculum_config import CurriculumNodeConfig
    policy = cfg.params('policy_node')
    ends = Endpoints(sim_node_format=policy.get('sim_node_format', Endpoints.sim_node_format),
                     envs_per_worker=envs_per_worker(cfg))
    lanes = [ends.driver(lane) for lane in range(cfg.launch.workers * envs_per_worker(cfg))]
    out = list(dict.fromkeys(lanes))
    if uses_curriculum(cfg):
        out.append(str(cfg.params('curriculum_node').get('driver', CurriculumNodeConfig.driver)).rstrip('/'))
    return out


def uses_curriculum(cfg: RunSpec) -> bool:
    return cfg.launch.uses_curriculum


def absolute_paths(files: List[str]) -> List[str]:
    """--demonstrations as trl_train.demonstrations keeps them: absolute, so a resume compares like with like."""
    return [str(pathlib.Path(f).resolve()) for f in files]


def demonstration_files(cfg: RunSpec) -> List[str]:
    """trl_train.demonstrations; ValueError for files given to a variant that uses none, or none for a variant
    that needs them."""
    files, variant = cfg.launch.demonstrations, cfg.launch.variant
    if files and variant not in DEMONSTRATION_VARIANTS:
        raise ValueError(f"trl_train.demonstrations: --variant {variant} uses none (only "
                         f"{' and '.join(DEMONSTRATION_VARIANTS)} do)")
    if variant in DEMONSTRATION_VARIANTS and not files:
        raise ValueError(f'--variant {variant}: needs a demonstration: --demonstrations FILE [FILE ...] or '
                         f'trl_train.demonstrations (state files, one trajectory each; trl_sim.maze.demonstration '
                         f'makes a maze\'s)')
    return list(files)


def until(cfg: RunSpec) -> str:
    return 'task_start' if not uses_curriculum(cfg) else cfg.launch.until


def mastery_threshold(cfg: RunSpec) -> float:
    """The curriculum's mastery threshold (TRLConfig's default when the config leaves it out): also the bar of
    the task-start curve and of the final evaluation."""
    from trl_learning.trl_config import TRLConfig
    return cfg.typed(TRLConfig, 'curriculum_node').mastery_threshold


def set_record(cfg: RunSpec, record: bool, storage: Optional[str] = None) -> None:
    """--record [--storage S]: whether this start records its bag, and in which storage (trl_train.record_storage
    of the config, else sqlite3). ValueError for a storage the recorder does not write, or --storage alone."""
    if storage is not None:
        if not record:
            raise ValueError(f'--storage {storage}: only with --record (the storage of the bag it records)')
        cfg.launch.record_storage = storage
    if cfg.launch.record_storage not in RECORD_STORAGES:
        raise ValueError(f"--storage {cfg.launch.record_storage}: one of {', '.join(RECORD_STORAGES)}")
    cfg.launch.record = bool(record)


def resolve(cfg: RunSpec, run_dir: pathlib.Path, workers: Optional[int] = None,
            variant: Optional[str] = None, record: bool = False,
            envs: Optional[int] = None, max_env_steps: Optional[int] = None,
            until_: Optional[str] = None, drivers: Optional[str] = None,
            storage: Optional[str] = None, demonstrations: Optional[List[str]] = None,
            preset: Optional[str] = None) -> RunSpec:
    """A copy with the command-line overrides and the run folder's paths filled in, relative to the run folder
    (`run_dir` is where it will be; session_config makes them absolute for the nodes). `envs`: the policy node's
    a3c.envs_per_worker (--envs-per-worker); `max_env_steps`: the budget (--budget-steps, 0 = none); `until_`:
    when the run ends (UNTIL); `demonstrations`: trl_train.demonstrations (--demonstrations); `preset`: one of
    PRESETS (--preset; else the config's trl_train.preset, if any)."""
    given = {'workers': workers, 'variant': variant, 'max_env_steps': max_env_steps, 'until': until_,
             'drivers': drivers, 'preset': preset,
             'demonstrations': None if demonstrations is None else absolute_paths(demonstrations)}
    out = cfg.replace(**{k: v for k, v in given.items() if v is not None})
    launch = out.launch
    for name, value in (('workers', launch.workers), ('max_env_steps', launch.max_env_steps)):
        if isinstance(value, bool) or not isinstance(value, int):  # a caller's, not argparse's
            raise ValueError(f'{run_spec.flag_of(name)} {value!r}: must be an integer')
    launch.validate()
    if launch.preset:
        for node, values in PRESETS[launch.preset].items():
            out.params(node).update(copy.deepcopy(values))
    if launch.external:
        if not launch.goal:
            raise ValueError('--drivers external: the config needs trl_train.goal, a goal file recorded on the '
                             'driver (trl driver record-goal NAMESPACE FILE)')
        if launch.keyframes == 'shipped':
            raise ValueError("--drivers external: keyframes 'shipped' are a trl_sim task's; give a keyframe "
                             'file recorded on the driver (trl driver record-keyframe)')
    if envs is not None:
        if isinstance(envs, bool) or not isinstance(envs, int) or envs < 1:
            raise ValueError(f'--envs-per-worker {envs}: must be >= 1')
        out.params('policy_node').setdefault('a3c', {})['envs_per_worker'] = envs
    envs_per_worker(out)
    if not launch.external:
        out.params('sim_node').setdefault('task', launch.task)  # the sim node's own default is another task
    if 'envs' in out.params('sim_node'):
        raise ValueError("/**/sim_node: envs is set by the launcher (a3c.envs_per_worker of the policy_node, or "
                         "--envs-per-worker), not in the config")
    if 'workers' in (out.params('policy_node').get('a3c') or {}):  # before the launcher sets it below
        raise ValueError('/**/policy_node a3c.workers: set by the launcher from trl_train.workers (--workers), '
                         'not in the config')
    set_record(out, record, storage)
    v = launch.variant
    # run-folder paths relative to the run folder (params.yaml stays valid when the folder moves)
    out.params('tendency_node')['run_dir'] = '.'
    if v == 'trl':  # the observations' spec from lane 0's driver, wherever the config puts the drivers
        out.params('tendency_node').setdefault('task_spec', driver_prefixes(out)[0] + '/task_spec')
    curriculum = out.params('curriculum_node')
    curriculum.update(run_dir='.', variant=v, goal_file='goal.yaml')
    if launch.keyframes:
        curriculum['keyframes_file'] = 'keyframes.yaml'
    policy = out.params('policy_node')
    policy.update(run_dir='.', variant='plain' if v in NO_CURRICULUM else v, max_env_steps=launch.max_env_steps)
    if v in NO_CURRICULUM:
        policy['curriculum'] = ''  # every episode from the task start (or the demonstration's states)
        curriculum['variant'] = 'plain'  # (not started; kept valid so the file still reads as a ROS param file)
    if v == 'curiosity':
        policy.setdefault('a3c', {})['curiosity'] = True
    if demonstration_files(out):
        policy.update(baseline=v, demonstration_dir=DEMONSTRATION_DIR)
    policy.setdefault('a3c', {})['workers'] = launch.workers
    return out


def session_config(cfg: RunSpec, run_dir: pathlib.Path) -> RunSpec:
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


def _relative_to_run(cfg: RunSpec) -> None:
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


def write_params(cfg: RunSpec, path: pathlib.Path) -> pathlib.Path:
    """<run>/params.yaml: the node sections (what the nodes get, run-folder paths relative) and the launcher
    section as a `trl_train` copy in launcher.yaml, so a resumed run starts exactly the same suite. Each file
    starts with _HEADER and ends with its _END line, so a copy cut short shows."""
    path.parent.mkdir(parents=True, exist_ok=True)
    launcher = path.parent / 'launcher.yaml'
    _atomic_text(path, _HEADER + _dump(cfg.sections) + _END.format(name=path.name))
    _atomic_text(launcher, _HEADER + _dump({'trl_train': cfg.launch.to_mapping()}) + _END.format(name=launcher.name))
    return path


def write_session_params(cfg: RunSpec, run_dir: pathlib.Path) -> pathlib.Path:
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


def read_run_config(run_dir: pathlib.Path) -> RunSpec:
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
    upgrade_sections(sections)
    if not isinstance(launch, dict) or not isinstance(launch.get('trl_train'), dict):
        raise ValueError(f'{launcher}: corrupt (no trl_train section)')
    try:
        spec = LaunchSpec.from_mapping(launch['trl_train'], str(launcher)).validate()
    except ValueError as exc:
        raise ValueError(f'{launcher}: corrupt ({exc})') from None
    variant = spec.variant
    missing = _first_missing_value(sections)
    if missing is not None:
        raise ValueError(f'{params}: corrupt (parameter {missing} has no value)')
    needed = {'sim_node': (), 'curriculum_node': ('run_dir', 'goal_file'), 'policy_node': ('run_dir',)}
    if variant in NO_CURRICULUM:
        del needed['curriculum_node']
    if spec.external:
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
    cfg = RunSpec(spec, sections)
    try:
        envs_per_worker(cfg)
    except ValueError as exc:
        raise ValueError(f'{params}: corrupt ({exc})') from None
    _relative_to_run(cfg)
    return cfg


def plan(cfg: RunSpec, eval_only: bool = False) -> List[NodeLaunch]:
    """Nodes in start order (drivers first); they are stopped in reverse order, the policy first."""
    workers, envs = cfg.launch.workers, envs_per_worker(cfg)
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
    if cfg.launch.variant == 'trl':
        nodes.append(NodeLaunch('tendency_node', 'trl_learning', 'tendency_node', '/trl'))
    if uses_curriculum(cfg):
        nodes.append(NodeLaunch('curriculum_node', 'trl_learning', 'curriculum_node', '/trl'))
    if cfg.launch.record:
        topics = [str(t) for t in cfg.launch.record_topics]
        # the bag folder: the launcher sets launch.bag to an absolute path in the run folder (bag, bag-2 ...)
        nodes.append(NodeLaunch('recorder', 'trl_tools', 'recorder', '/trl',
                                ['-p', f'topics:={yaml.safe_dump(topics, default_flow_style=True).strip()}',
                                 '-p', f'output:={cfg.launch.bag or "bag"}',
                                 '-p', f'storage:={cfg.launch.record_storage}']))
    nodes.append(NodeLaunch('policy_node', 'trl_learning', 'policy_node', '/trl'))
    return nodes
