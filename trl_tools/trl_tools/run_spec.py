"""A run, typed: what `trl train` resolves once from a task config and the command line (launch_plan.resolve),
writes into the run folder (params.yaml and launcher.yaml) and reads back from it (launch_plan.read_run_config)
for --resume, `trl eval`, the plots and the reports.

A `RunSpec` is the launcher's part, `LaunchSpec` (a task config's trl_train section, typed), and one ROS 2
parameter section per node, each read by that node's own config dataclass (the node suite's nodes declare them;
the embedded engine reads them with trl_common.typed_params). Each setting is declared once, with its default
and its docstring; `trl train`'s flags are made from LaunchSpec's fields (add_flags), each field's docstring its
help. A key that no field knows is refused, naming the nearest field.
"""
import copy
import dataclasses
from typing import Dict, List

from trl_common.typed_params import coerce, field_docs, refuse_unknown

# the curriculum's variants (TRLConfig.variant), and the variants with no curriculum at all (no curriculum or
# tendency node): plain_a3c, every episode from the task start (the reference that shows why a curriculum is
# needed), and the learning-from-demonstration baselines of the paper's Fig. 6 (trl_learning.demonstrations):
# data_efficient (episodes start on the demonstration, Popov et al.) and pbrs_demo (potential-based shaping from
# it, Brys et al.), both given trl_train.demonstrations (state files, one trajectory each), and curiosity (A3C from
# the task start with ICM's intrinsic reward, Pathak et al.: the Table 2 baseline; trl_learning.curiosity)
NO_CURRICULUM = ('plain_a3c', 'data_efficient', 'pbrs_demo', 'curiosity')
DEMONSTRATION_VARIANTS = ('data_efficient', 'pbrs_demo')
RUN_VARIANTS = ('trl', 'rcg', 'plain') + NO_CURRICULUM
# when a run ends: 'curriculum' when the curriculum is done (then the final evaluation judges it), 'task_start'
# when the task-start curve (task_start_eval.csv) reaches the mastery threshold (plain_a3c always)
UNTIL = ('curriculum', 'task_start')
# who serves the drivers: 'sim' (the launcher starts a sim_node per worker and one for the curriculum) or
# 'external' (robot drivers, or simulators of your own, already running at the drivers' namespaces; the goal and
# keyframes come from files recorded on them: trl_train.goal, trl_train.keyframes)
DRIVERS = ('sim', 'external')
RECORD_STORAGES = ('sqlite3', 'mcap')  # the recorder's (trl_tools.bags.STORAGES)
# Named sets of node parameters laid over a task config (trl_train.preset, `trl train --preset`). 'paper': Alg. 2 as
# the paper writes it, whatever options the task's config chose: uniform random walks (walk_rule), SuccessRate
# over m whole episodes (candidate_max_steps 0: the task's limit), Eq. 4 in its own form (eq4_scaling), every
# extension from x_i (extension_walk), one candidate measured at a time (candidate_batch) with all its m rollouts
# (candidate_stop), the walk adapted after K rejections in a row (walk_adaptation, our default: the paper is
# silent), candidates' episodes trained on as any (candidate_learning), as many of them out at once as lanes ask
# (candidate_lanes), P_i's episodes as long as the task's (phase_max_steps); it fits every task.
# A shipped config may hold other measured options; this one flag brings the paper's rule back.
PRESETS = {'paper': {'curriculum_node': {'walk_rule': 'uniform', 'candidate_max_steps': 0, 'eq4_scaling': 'paper',
                                         'extension_walk': 'restart', 'candidate_batch': 1, 'candidate_stop': 'full',
                                         'walk_adaptation': 'run', 'candidate_learning': 'all',
                                         'candidate_lanes': 0, 'phase_max_steps': 0, 'previous_phase_replay': 0.0}}}


def _flag(name: str, **argparse_kwargs):
    """Field metadata: the `trl train` flag that sets this field (add_flags)."""
    return {'flag': name, 'argparse': argparse_kwargs}


@dataclasses.dataclass
class LaunchSpec:
    """The launcher's settings of a run (a task config's trl_train section)."""

    task: str = ''
    """The task the sim nodes run (trl_sim: maze7, maze11, maze40, maze100, grasp, conveyance, pick_and_place,
    mario); with --drivers external, the name the run folder and the reports use. Required."""
    workers: int = dataclasses.field(default=2, metadata=_flag('--workers', metavar='N'))
    """A3C workers, each with its own sim node (the policy node's a3c.workers is set from it)."""
    variant: str = dataclasses.field(default='trl', metadata=_flag('--variant', choices=RUN_VARIANTS))
    """trl (tendency, no history), rcg (history, no tendency), plain (neither), plain_a3c (no curriculum: every
    episode from the task start); the baselines of Fig. 6, with no curriculum: data_efficient (episodes start on
    the demonstration, Popov et al.), pbrs_demo (potential-based shaping from it, Brys et al.); curiosity (A3C
    from the task start with ICM's intrinsic reward, Pathak et al.)."""
    demonstrations: List[str] = dataclasses.field(default_factory=list, metadata=_flag(
        '--demonstrations', nargs='+', metavar='FILE'))
    """State files, one trajectory each, in order: what data_efficient and pbrs_demo learn from (a single path is
    a list of one)."""
    max_env_steps: int = dataclasses.field(default=0, metadata=_flag('--budget-steps', metavar='S'))
    """Stop after this many env steps in all (0: no budget); the final evaluation then judges the run."""
    until: str = dataclasses.field(default='curriculum', metadata=_flag('--until', choices=UNTIL))
    """End when the curriculum is done (curriculum), or when the task-start curve (task_start_eval.csv) reaches
    the mastery threshold (task_start; the variants without a curriculum always)."""
    drivers: str = dataclasses.field(default='sim', metadata=_flag('--drivers', choices=DRIVERS))
    """sim: start a sim_node per worker and one for the curriculum; external: start none, wait for drivers
    already serving at the configured namespaces (robots); the goal and keyframes from the goal and keyframes
    files."""
    goal: str = ''
    """With --drivers external: the goal file recorded on the driver (trl driver record-goal NAMESPACE FILE)."""
    keyframes: str = ''
    """Key states of Alg. 3: '' none, 'shipped' the trl_sim task's own, or a keyframe file (trl driver
    record-keyframe)."""
    preset: str = dataclasses.field(default='', metadata=_flag('--preset', choices=tuple(PRESETS)))
    """paper: Alg. 2 as the paper writes it, whatever the task config chose (uniform random walks, SuccessRate
    over m whole episodes, Eq. 4 in its own form, every extension from x_i, one candidate at a time);
    trl_tools.run_spec.PRESETS. Empty: the config's own options."""
    max_minutes: float = dataclasses.field(default=15.0, metadata=_flag('--max-minutes', metavar='MIN'))
    """Time budget of the training, in minutes."""
    eval_episodes: int = dataclasses.field(default=50, metadata=_flag('--eval-episodes', metavar='N'))
    """Episodes of the final evaluation from the task start."""
    no_final_eval: bool = dataclasses.field(default=False, metadata=_flag('--no-final-eval'))
    """End without the final evaluation: summary.json still comes (its final_eval says 'skipped'), and the exit
    code is 0 when the task-start curve reached the mastery threshold. Every end runs it otherwise: the step
    budget, the time budget, the curriculum's end and Ctrl-C (a second Ctrl-C skips it)."""
    record: bool = dataclasses.field(default=False, metadata=_flag('--record'))
    """Record record_topics to <run>/bag (a rosbag2 folder)."""
    record_topics: List[str] = dataclasses.field(default_factory=list)
    """The topics --record records (absolute names)."""
    record_storage: str = dataclasses.field(default='sqlite3', metadata=_flag('--storage', choices=RECORD_STORAGES))
    """The bag's storage with --record."""
    bag: str = ''
    """Set by the launcher: the bag folder of this start (bag, bag-2, ...), absolute."""

    @classmethod
    def from_mapping(cls, given: Dict, where: str) -> 'LaunchSpec':
        """A trl_train section, typed: each value coerced to its field's type, a key no field knows refused,
        naming the nearest (`where`: the file, for the message)."""
        if not isinstance(given, dict):
            raise ValueError(f'{where}: trl_train must be a mapping')
        refuse_unknown(given, [f.name for f in dataclasses.fields(cls)], f'{where}: trl_train')
        values, defaults = dict(given), cls()
        if isinstance(values.get('demonstrations'), str):
            values['demonstrations'] = [values['demonstrations']]
        for key in ('goal', 'keyframes', 'preset', 'bag'):
            if values.get(key) is None:
                values[key] = ''  # `key:` with nothing after it: none
        typed = {name: coerce(f'trl_train.{name}', value, getattr(defaults, name)) for name, value in values.items()}
        return dataclasses.replace(defaults, **typed)

    def to_mapping(self) -> Dict:
        return dataclasses.asdict(self)

    def validate(self) -> 'LaunchSpec':
        """ValueError naming the flag (or trl_train key) of the first bad value."""
        if not self.task:
            raise ValueError('trl_train.task is required')
        if self.workers < 1:
            raise ValueError(f'--workers {self.workers}: must be >= 1')
        for name, choices in (('variant', RUN_VARIANTS), ('until', UNTIL), ('drivers', DRIVERS),
                              ('record_storage', RECORD_STORAGES)):
            if getattr(self, name) not in choices:
                raise ValueError(f'{flag_of(name)} {getattr(self, name)}: one of {", ".join(choices)}')
        if self.preset and self.preset not in PRESETS:
            raise ValueError(f'--preset {self.preset}: one of {", ".join(PRESETS)}')
        if self.max_env_steps < 0:
            raise ValueError(f'--budget-steps {self.max_env_steps}: must be an integer >= 0 (0 = no budget)')
        if not self.max_minutes > 0:
            raise ValueError(f'--max-minutes {self.max_minutes}: must be > 0')
        if self.eval_episodes < 1:
            raise ValueError(f'--eval-episodes {self.eval_episodes}: must be >= 1')
        if not all(isinstance(f, str) and f for f in self.demonstrations):
            raise ValueError(f'trl_train.demonstrations = {self.demonstrations!r}: a state file, or a list of '
                             f'them (one trajectory each)')
        return self

    @property
    def uses_curriculum(self) -> bool:
        return self.variant not in NO_CURRICULUM

    @property
    def external(self) -> bool:
        return self.drivers == 'external'


def flag_of(name: str) -> str:
    """The `trl train` flag of LaunchSpec field `name` (trl_train.<name> for a field without one)."""
    field = {f.name: f for f in dataclasses.fields(LaunchSpec)}[name]
    return field.metadata.get('flag', f'trl_train.{name}')


def flag_fields() -> List[dataclasses.Field]:
    return [f for f in dataclasses.fields(LaunchSpec) if 'flag' in f.metadata]


def add_flags(parser, names=None, about: Dict[str, str] = None) -> None:
    """LaunchSpec's flags on an argparse parser (`names`: only these fields), each field's docstring its help,
    then where its default comes from (`about`: other words for that, per field: an experiment's). Each parses
    to the field's type, None when not given (the config's value then stands)."""
    docs = field_docs(LaunchSpec)
    for field in flag_fields():
        if names is not None and field.name not in names:
            continue
        kwargs = dict(field.metadata['argparse'])
        default = field.default if field.default is not dataclasses.MISSING else field.default_factory()
        if isinstance(default, bool):
            kwargs['action'] = 'store_true'
        elif not isinstance(default, list):
            kwargs.setdefault('type', type(default))
        if 'choices' in kwargs:
            kwargs['choices'] = list(kwargs['choices'])
        text = docs[field.name] + (f' {about[field.name]}' if about and field.name in about else
                                   f" Default: the task config's trl_train.{field.name}, else {default!r}.")
        parser.add_argument(field.metadata['flag'], dest=field.name, help=text.replace('%', '%%'),
                            default=None if not isinstance(default, bool) else False, **kwargs)


@dataclasses.dataclass
class RunSpec:
    """A run: the launcher's settings and each node's parameter section (as the ROS 2 parameter file holds it,
    '/**/<node>' -> {'ros__parameters': {...}})."""

    launch: LaunchSpec
    sections: Dict

    @property
    def name(self) -> str:
        return self.launch.task

    def params(self, node: str) -> Dict:
        return self.sections.setdefault(f'/**/{node}', {'ros__parameters': {}})['ros__parameters']

    def typed(self, cls, node: str, group: str = ''):
        """The node's section (or its `group`, such as the policy node's a3c) read by its config dataclass `cls`:
        each value coerced as the node would, the dataclass's defaults for the rest; not validated (the node
        does that when it starts). What the launcher reads of a node's settings, so none has a second default."""
        params = self.params(node)
        params = (params.get(group) or {}) if group else params
        prefix = f'{group}.' if group else ''
        names = {f.name for f in dataclasses.fields(cls)}
        defaults = cls()
        return dataclasses.replace(defaults, **{k: coerce(prefix + k, v, getattr(defaults, k))
                                                for k, v in params.items() if k in names})

    def replace(self, **launch) -> 'RunSpec':
        """A copy with these LaunchSpec fields changed (an experiment's variant of a base spec)."""
        return RunSpec(dataclasses.replace(self.launch, **copy.deepcopy(launch)), copy.deepcopy(self.sections))

    def copy(self) -> 'RunSpec':
        return self.replace()

    def to_mapping(self) -> Dict:
        """What a task config file holds: trl_train and the node sections."""
        return {'trl_train': self.launch.to_mapping(), **copy.deepcopy(self.sections)}


NODE_SECTIONS = ('sim_node', 'tendency_node', 'curriculum_node', 'policy_node')
ROS_PARAMETERS = ('use_sim_time',)  # every ROS 2 node has it


def node_fields() -> Dict[str, List[str]]:
    """Each node's parameter names, from its config dataclasses (the names the node declares); the policy node's
    a3c.* as 'a3c'."""
    from trl_learning.a3c import A3CConfig
    from trl_learning.curriculum_config import REWARD_PARAMETERS, CurriculumNodeConfig
    from trl_learning.policy_config import PolicyNodeConfig
    from trl_learning.tendency_config import TendencyNodeConfig
    from trl_learning.trl_config import TRLConfig
    from trl_sim.sim_config import SimNodeConfig

    def names(*classes, drop=()):
        return [f.name for c in classes for f in dataclasses.fields(c) if f.name not in drop] + list(ROS_PARAMETERS)
    return {'sim_node': names(SimNodeConfig), 'tendency_node': names(TendencyNodeConfig),
            'curriculum_node': names(CurriculumNodeConfig, TRLConfig, drop=REWARD_PARAMETERS),
            'policy_node': names(PolicyNodeConfig) + ['a3c'], 'a3c': names(A3CConfig)}


# Parameters that a run folder of an earlier version may hold: (node, old name) -> (new name, old value -> new)
RENAMED = {('curriculum_node', 'candidate_rollouts_train'): ('candidate_learning', {True: 'all', False: 'none'})}


def upgrade_sections(sections: Dict) -> Dict:
    """A run folder's node sections with RENAMED parameters under their new names (so that --resume, trl eval
    and the reports read runs made before a rename); the sections of a config are not upgraded: check_sections
    names the new parameter instead."""
    for (node, old), (new, values) in RENAMED.items():
        params = sections.get(f'/**/{node}', {}).get('ros__parameters', {})
        if old in params and new not in params:
            params[new] = values[params.pop(old)]
    return sections


def check_sections(sections: Dict, where: str) -> None:
    """ValueError for a node section no node of the suite has, or a parameter its node does not declare, naming
    the nearest one (the nodes refuse it too, but only once started)."""
    for (node, old), (new, values) in RENAMED.items():
        if old in sections.get(f'/**/{node}', {}).get('ros__parameters', {}):
            raise ValueError(f'{where}: /**/{node}: {old} is now {new} ('
                             + ', '.join(f'{k} -> {v}' for k, v in values.items()) + ')')
    known = node_fields()
    refuse_unknown([k.replace('/**/', '', 1) for k in sections], NODE_SECTIONS, f'{where}: node section')
    for key, section in sections.items():
        node = key.replace('/**/', '', 1)
        params = section['ros__parameters']
        refuse_unknown(params, known[node], f'{where}: /**/{node}')
        if node == 'policy_node' and params.get('a3c') is not None:
            if not isinstance(params['a3c'], dict):
                raise ValueError(f'{where}: /**/policy_node a3c must be a mapping')
            refuse_unknown(params['a3c'], known['a3c'], f'{where}: /**/policy_node a3c')
