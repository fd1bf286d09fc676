"""The paper's experiments as data (no rclpy): each Experiment's tasks, variants (what each changes in a run's
config), seeds and budget (EXPERIMENTS), and the names of their runs (run_name). `trl experiment` runs them
(trl_tools.experiment); their report (trl_tools.experiment_report) reads them to lay out its tables and figures.
"""
import dataclasses
from typing import Dict, List


@dataclasses.dataclass
class Variant:
    name: str                          # runs.csv's variant
    launcher: Dict                     # LaunchSpec fields replaced (run_config)
    params: Dict = dataclasses.field(default_factory=dict)  # node -> {parameter: value}
    about: str = ''


@dataclasses.dataclass
class Experiment:
    name: str
    paper: str                         # what of the paper it reproduces
    tasks: List[str]
    variants: List[Variant]
    seeds: int = 3
    budget_steps: int = 700_000
    about: str = ''
    # tasks each finished run's policy is also evaluated on (`trl eval RUN --task T`: eval-<T>.json in its folder;
    # the report's transfer table): Table 2's levels 1-2 and 1-3 for policies trained on 1-1
    transfer: List[str] = dataclasses.field(default_factory=list)
    # the paper's numbers the report shows next to ours: variant -> task -> value (Table 2: completion degree)
    paper_numbers: Dict[str, Dict[str, float]] = dataclasses.field(default_factory=dict)

    def variant(self, name: str) -> Variant:
        for v in self.variants:
            if v.name == name:
                return v
        raise ValueError(f"experiment {self.name}: unknown variant '{name}'; known: "
                         f"{', '.join(v.name for v in self.variants)}")


# The keyframes experiment on a maze layout without shipped keyframes (a generated maze11, say): this many along
# the shortest path, at k / 3 of the way. Our choice for the smaller mazes: maze100's 8 lie ~67 steps apart at a
# max_walk_steps of 40 (1.7 x); maze11's 38-step path with 2 gives ~13 steps apart at its 10 (1.3 x).
PATH_KEYFRAMES = 2


# Table 2's budget here: 100,000 env steps per run, ~1.5 h at the 14-32 env steps/s the node suite gives Mario on 2
# cores (docs/results.md); the paper trained ~21 h on 8 threads with a GPU. Our choice: what one session affords.
MARIO_TABLE_BUDGET = 100_000


def _fixed(x: int) -> Variant:
    return Variant(f'fixed{x}', {'variant': 'trl'},
                   {'curriculum_node': {'step_size_mode': 'fixed', 'fixed_step_size': x}},
                   f'TRL with a fixed walk length x = {x} instead of Eq. 4')


EXPERIMENTS = {e.name: e for e in [
    Experiment('ablation', 'Fig. 3', ['maze40'], [
        Variant('trl', {'variant': 'trl'}, about='tendency reward, no history (the paper\'s method)'),
        Variant('rcg', {'variant': 'rcg'}, about='reverse curriculum generation: history, no tendency '
                '(Florensa et al. 2017)'),
        Variant('neither', {'variant': 'plain'}, about='the curriculum with neither tendency nor history'),
        Variant('plain_a3c', {'variant': 'plain_a3c'}, about='A3C from the task start, no curriculum'),
    ], about='what the tendency reward and the history each bring'),
    Experiment('phase-admin', 'Fig. 4', ['maze40'], [
        Variant('administrator', {'variant': 'trl'}, {'curriculum_node': {'step_size_mode': 'administrator'}},
                'x_i from Eq. 4, the paper\'s form'),
        Variant('administrator_relative', {'variant': 'trl'},
                {'curriculum_node': {'step_size_mode': 'administrator', 'eq4_scaling': 'relative'}},
                'x_i from Eq. 4 on (N_i - mean) / mean (TRLConfig.eq4_scaling)'),
        _fixed(5), _fixed(10),
    ], about='the phase administrator (Eq. 4) against fixed walk lengths'),
    Experiment('keyframes', 'Fig. 6 and 10', ['maze100'], [
        Variant('keyframes', {'variant': 'trl', 'keyframes': 'experiment'},
                about='the task\'s keyframe set: maze100\'s 8 shipped keyframes; on a maze layout that ships '
                f'none, {PATH_KEYFRAMES} along its shortest path (trl_sim.maze.path_keyframes)'),
        Variant('misleading', {'variant': 'trl', 'keyframes': 'misleading'},
                about='that set with misleading keyframes mixed in, half as many and at least 2 (4 with maze100\'s '
                '8): dead ends off the solution path (trl_sim.maze.misleading_keyframes)'),
    ], budget_steps=3_000_000, about='robustness to misleading keyframes'),
    Experiment('demonstrations', 'Fig. 6', ['maze100'], [
        Variant('trl', {'variant': 'trl', 'keyframes': 'experiment'},
                about='TRL with reasonable keyframes: the keyframes experiment\'s set, states of the reasonable '
                'demonstration'),
        Variant('trl_unreasonable', {'variant': 'trl', 'keyframes': 'detour'},
                about='TRL with unreasonable keyframes: that set plus the detour cells of the unreasonable '
                'demonstration (trl_sim.maze.misleading_keyframes, before_exit)'),
        Variant('data_efficient', {'variant': 'data_efficient', 'demonstrations': 'experiment'},
                about='data-efficient RL (Popov et al. 2017): episodes start on the reasonable demonstration, '
                'the shortest path (trl_sim.maze.demonstration)'),
        Variant('data_efficient_unreasonable', {'variant': 'data_efficient', 'demonstrations': 'detour'},
                about='the same on the unreasonable demonstration: the shortest path with a side trip to each '
                'detour cell'),
        Variant('pbrs', {'variant': 'pbrs_demo', 'demonstrations': 'experiment'},
                about='PBRS from demonstration (Brys et al. 2015) on the reasonable demonstration'),
        Variant('pbrs_unreasonable', {'variant': 'pbrs_demo', 'demonstrations': 'detour'},
                about='PBRS from the unreasonable demonstration'),
    ], budget_steps=3_000_000, about='TRL with keyframes against two learning-from-demonstration baselines, each '
       'with reasonable and unreasonable keyframes / demonstrations'),
    Experiment('grasp', 'Sec. 5.4', ['grasp'], [
        Variant('trl', {'variant': 'trl', 'keyframes': 'shipped'}, about='TRL with the 5 shipped keyframes'),
    ], seeds=1, budget_steps=2_000_000, about='the grasp task trained to 80 % task-start success'),
    Experiment('mario-table', 'Table 2', ['mario'], [
        Variant('trl', {'variant': 'trl'},
                about='TRL with the 4 shipped keyframes of 1-1 (trl_tools/config/mario.yaml)'),
        Variant('curiosity', {'variant': 'curiosity'}, about='A3C from the task start with ICM\'s intrinsic reward '
                '(Pathak et al. 2017), no curriculum'),
    ], seeds=1, budget_steps=MARIO_TABLE_BUDGET, transfer=['mario1-2', 'mario1-3'],
        paper_numbers={'trl': {'mario': 1.00, 'mario1-2': 0.22, 'mario1-3': 0.17},
                       'curiosity': {'mario': 0.28, 'mario1-2': 0.01, 'mario1-3': 0.12}},
        about='completion degree on 1-1, 1-2 and 1-3 of policies trained on 1-1 (App. E.1)'),
]}


def run_name(task: str, variant: str, seed: int) -> str:
    return f'{task_name(task)}-{variant}-seed{seed}'


def task_name(task: str) -> str:
    """The task of a task config (a shipped name or a config file's trl_train.task)."""
    from trl_tools import launch_plan
    return launch_plan.task_config(task).name if task.endswith(('.yaml', '.yml')) else task
