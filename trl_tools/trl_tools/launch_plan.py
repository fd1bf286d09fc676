"""What `trl train` starts, as data (no processes here): the task config, the run folder, one command per node.

A task config (trl_tools/config/<task>.yaml) is a ROS 2 parameter file with one wildcard section per node and a
`trl_train` section for the launcher. The launcher resolves it (command-line overrides, run-folder paths, the
goal and keyframe files it writes) into <run>/params.yaml, which every node gets as --params-file, the way
ros2 launch passes parameters. Namespaces: /trl/worker<w>/sim_node (one per A3C worker),
/trl/curriculum/sim_node (the curriculum's own driver), /trl/tendency_node, /trl/curriculum_node,
/trl/policy_node, /trl/recorder.
"""
import copy
import dataclasses
import datetime
import pathlib
from typing import Dict, List, Optional

import yaml

LAUNCHER_KEYS = {'task', 'workers', 'variant', 'keyframes', 'record_topics', 'max_minutes', 'eval_episodes'}
NODE_SECTIONS = ('sim_node', 'tendency_node', 'curriculum_node', 'policy_node')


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


def resolve(cfg: TaskConfig, run_dir: pathlib.Path, workers: Optional[int] = None,
            variant: Optional[str] = None, record: bool = False) -> TaskConfig:
    """A copy with the command-line overrides and the run folder's paths filled in."""
    out = copy.deepcopy(cfg)
    if workers is not None:
        out.launcher['workers'] = workers
    if variant is not None:
        out.launcher['variant'] = variant
    out.launcher['record'] = bool(record)
    w, v = int(out.launcher.get('workers', 2)), str(out.launcher.get('variant', 'trl'))
    if w < 1:
        raise ValueError(f'--workers {w}: must be >= 1')
    if v not in ('trl', 'rcg', 'plain'):
        raise ValueError(f"--variant {v}: one of trl, rcg, plain")
    run = str(run_dir.resolve())
    out.params('tendency_node')['run_dir'] = run
    curriculum = out.params('curriculum_node')
    curriculum.update(run_dir=run, variant=v, goal_file=str(run_dir.resolve() / 'goal.yaml'))
    if out.launcher.get('keyframes'):
        curriculum['keyframes_file'] = str(run_dir.resolve() / 'keyframes.yaml')
    policy = out.params('policy_node')
    policy.update(run_dir=run, variant=v)
    policy.setdefault('a3c', {})['workers'] = w
    return out


def write_params(cfg: TaskConfig, path: pathlib.Path) -> pathlib.Path:
    """<run>/params.yaml: the node sections (what the nodes get) and the launcher section as a comment-free
    `trl_train` copy in launcher.yaml, so a resumed run starts exactly the same suite."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(cfg.sections, sort_keys=False))
    (path.parent / 'launcher.yaml').write_text(yaml.safe_dump({'trl_train': cfg.launcher}, sort_keys=False))
    return path


def read_run_config(run_dir: pathlib.Path) -> TaskConfig:
    """The resolved config of an existing run (for --resume and trl eval); names the file that is wrong."""
    params, launcher = run_dir / 'params.yaml', run_dir / 'launcher.yaml'
    for path in (params, launcher):
        if not path.is_file():
            raise ValueError(f'{path}: missing; is {run_dir} a trl train run folder?')
    loaded = {}
    for path in (params, launcher):
        try:
            loaded[path] = yaml.safe_load(path.read_text())
        except (OSError, yaml.YAMLError) as exc:
            raise ValueError(f'{path}: corrupt YAML ({str(exc).splitlines()[0]})') from exc
    sections, launch = loaded[params], loaded[launcher]
    if not isinstance(sections, dict) or not all(isinstance(s, dict) and 'ros__parameters' in s
                                                 for s in sections.values()):
        raise ValueError(f'{params}: corrupt (not a ROS 2 parameter file)')
    if not isinstance(launch, dict) or not isinstance(launch.get('trl_train'), dict):
        raise ValueError(f'{launcher}: corrupt (no trl_train section)')
    return TaskConfig(str(launch['trl_train'].get('task')), launch['trl_train'], sections)


def plan(cfg: TaskConfig, eval_only: bool = False) -> List[NodeLaunch]:
    """Nodes in start order (drivers first); they are stopped in reverse order, the policy first."""
    workers = int(cfg.launcher.get('workers', 2))
    nodes = [NodeLaunch(f'sim_worker{w}', 'trl_sim', 'sim_node', f'/trl/worker{w}') for w in range(workers)]
    if eval_only:
        return nodes[:1]
    nodes.append(NodeLaunch('sim_curriculum', 'trl_sim', 'sim_node', '/trl/curriculum'))
    if cfg.launcher.get('variant', 'trl') == 'trl':
        nodes.append(NodeLaunch('tendency_node', 'trl_learning', 'tendency_node', '/trl'))
    nodes.append(NodeLaunch('curriculum_node', 'trl_learning', 'curriculum_node', '/trl'))
    if cfg.launcher.get('record'):
        topics = [str(t) for t in cfg.launcher.get('record_topics') or []]
        nodes.append(NodeLaunch('recorder', 'trl_tools', 'recorder', '/trl',
                                ['-p', f'topics:={yaml.safe_dump(topics, default_flow_style=True).strip()}',
                                 '-p', f'output:={cfg.params("policy_node")["run_dir"]}/bag']))
    nodes.append(NodeLaunch('policy_node', 'trl_learning', 'policy_node', '/trl'))
    return nodes
