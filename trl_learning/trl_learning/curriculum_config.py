"""curriculum_node's typed configuration (its ROS parameters, with their descriptions), checked without ROS."""
import dataclasses
import pathlib
from typing import List

from trl_common.driver_timeouts import DriverTimeoutParameters
from trl_learning.driver_env import WALK_RULES
from trl_learning.start_tickets import LEARNINGS

# TRLConfig fields the curriculum does not use, and the node that does
REWARD_PARAMETERS = {'tendency_scale': 'policy_node', 'revisit_threshold': 'policy_node',
                     'revisit_window_fraction': 'policy_node', 'revisited_tendency': 'policy_node',
                     'hint_mapping': 'tendency_node'}


@dataclasses.dataclass
class CurriculumNodeConfig(DriverTimeoutParameters):
    driver: str = '/trl/curriculum/sim_node'
    """Service prefix of the driver the curriculum walks on (its own sim node, or a robot driver)."""
    tendency: str = '/trl/tendency_node'
    """Service prefix of the tendency node, trained after every phase (variant trl)."""
    num_actions: int = 0
    """Size of the driver's discrete action set (random walks draw from it); 0: the driver's task_spec's (set,
    it must agree with it)."""
    goal_file: str = ''
    """YAML (trl_common.state_files) whose first entry is the goal state s^g (paper Assumption 2). Required."""
    keyframes_file: str = ''
    """YAML (trl_common.state_files) of key states (Alg. 3); empty: none until ~/set_keyframes."""
    episode_counters: List[str] = dataclasses.field(default_factory=list)
    """Task extras that count time in an episode: zeroed in every start state, ignored by the kernel. Empty: the
    driver's task_spec's (set, it must agree with it)."""
    task_start_samples: int = 1
    """Resets sampled as P_task (more for tasks with random starts)."""
    nearby_steps: int = 2
    """Random-walk length of SampleNearby (Alg. 1, 3)."""
    walk_rule: str = 'uniform'
    """How RandomWalk (Alg. 2) and SampleNearby draw actions: 'uniform' (the paper's "randomly take x_i steps")
    or 'self_avoiding' (each action uniformly among those reaching a state the walk has not visited; a step
    that would end the episode is undone and another tried; trl_learning.driver_env)."""
    phase_episode_budget: int = 5000
    """A phase that is not mastered after this many counted episodes ends unmastered (N_i = the budget)."""
    final_window: int = 20
    """After P_i met P_task: train from the task start until the last final_window episodes succeed >=
    mastery_threshold; then the state is 'done'."""
    candidate_ticket_timeout_s: float = 600.0
    """Alg. 2's SuccessRate(s) is measured on exactly success_rollouts episodes started from the candidate s. One of
    them not reported after this long (its worker died) is written off and another is handed out. Far longer than
    an episode (a failing 1,600-step maze40 episode takes ~40 s through the suite, Mario's 1,000 steps ~2 min)."""
    candidate_max_steps: int = 0
    """Step limit of the episodes that measure a candidate's SuccessRate (Alg. 2); 0: the task's own limit, the
    paper's (it sets none apart). Not the paper's: a failing measurement then costs this many env steps instead of
    a whole episode (1,600 on maze40, 10 per candidate), and a success later than this counts as a failure. Pick
    it well above the steps a success from the frontier takes. A limit at or above the task's changes nothing.
    A capped episode is an ordinary failure everywhere else too: variant trl hands it to the tendency node as a
    failed episode (its states labelled as such), as it does an episode that runs out the task's limit."""
    phase_max_steps: int = 0
    """Our option: the step limit of the episodes from P_i's starts (its training, and the idle starts between
    phases), sent as SampleStart's max_steps like candidate_max_steps; 0 (the default, the paper's): the task's
    limit. The task start's episodes (P_task, the final phase and the evaluations) keep the task's limit. Why: on
    maze40 a failing episode runs the task's 1,600 steps and a success from the frontier ~150, so at 80 %
    mastery the failing fifth of P_i's episodes make ~3/4 of its training steps, with no reward in them; two of
    four breaks of the policy (to uniform) came within a new phase's first updates. Measured (docs/results.md,
    2026-12-25): it went as far as without it, and one of its two seeds broke all the same (during an
    extension)."""
    candidate_learning: str = 'all'
    """What the updates take from the episodes that measure a candidate's SuccessRate (Alg. 2); one of
    start_tickets.LEARNINGS. 'all' (the default; the paper does not say): they are ordinary A3C episodes.
    'none' (our option): the workers act on them and report them, and no update learns from them. 'gains' (our
    option): their steps train the critic, and the policy only where their advantage is positive (a success the
    critic did not expect); no entropy bonus. 'actor_gains' (our option): as 'gains', and the critic learns
    nothing from them. Why: on maze40 with candidates measured side by side
    (candidate_batch) up to 65 % of the env steps were candidates' episodes, most of them failing, and in 4 of 8
    runs of 3 M env steps the policy drifted to uniform (entropy ln 4) after a stretch with nearly every episode
    a failure. Measured (one seed each, docs/results.md, 2026-12-25): 'none' never went uniform in 3 runs but came
    37-86 steps out against 108; 'gains' went fastest and still broke, at 2.3 M."""
    candidate_lanes: int = 0
    """Our option: at most this many of a candidate batch's SuccessRate tickets out at once; the lanes beyond
    them train on P_i's idle starts meanwhile. 0 (the default): no bound, every lane that asks gets a
    candidate's ticket while any is left. Why: so that P_i's successes stay in every update while candidates,
    most of them failing, are measured (see candidate_learning)."""
    service_timeout_s: float = 30.0
    """A call to the tendency node without an answer to any attempt after this long fails the curriculum, naming
    it; the driver's services have their own deadlines (reset_timeout_s, set_state_timeout_s, step_timeout_s,
    get_state_timeout_s). The tendency update is an action with no fixed deadline: it is waited for while the
    tendency node is up."""
    service_retry_s: float = 1.0
    """A call whose reply has not come after this long is sent again with the same request_id; each further
    wait doubles, up to service_timeout_s in all."""
    max_keyframes: int = 64
    """Most keyframes ~/set_keyframes accepts (each is tried on the driver before it is accepted)."""
    run_dir: str = ''
    """Folder of curriculum.json, phases.csv, phase_states.csv, status.json; empty: nothing is saved."""

    def validate(self) -> 'CurriculumNodeConfig':
        if not self.goal_file:
            raise ValueError('parameter goal_file: required (a YAML file whose first entry is the goal state)')
        if self.num_actions < 0:
            raise ValueError(f"parameter num_actions = {self.num_actions}: must be >= 1 (or 0: the driver's "
                             f"task_spec's)")
        for name in ('task_start_samples', 'nearby_steps', 'phase_episode_budget', 'final_window'):
            if getattr(self, name) < 1:
                raise ValueError(f'parameter {name} = {getattr(self, name)}: must be >= 1')
        if self.walk_rule not in WALK_RULES:
            raise ValueError(f'parameter walk_rule = {self.walk_rule!r}: one of {", ".join(WALK_RULES)}')
        if not 0 <= self.candidate_max_steps < 1 << 32:  # SampleStart's max_steps is a uint32
            raise ValueError(f"parameter candidate_max_steps = {self.candidate_max_steps}: must be >= 0 (0: the "
                             f"task's own step limit) and <= 4294967295 (SampleStart's uint32)")
        if not 0 <= self.phase_max_steps < 1 << 32:  # SampleStart's max_steps is a uint32
            raise ValueError(f'parameter phase_max_steps = {self.phase_max_steps}: must be >= 0 (0: the task\'s '
                             f'limit) and <= 4294967295')
        if self.candidate_learning not in LEARNINGS:
            raise ValueError(f'parameter candidate_learning = {self.candidate_learning!r}: one of '
                             f'{", ".join(LEARNINGS)}')
        if not 0 <= self.candidate_lanes < 1 << 16:
            raise ValueError(f'parameter candidate_lanes = {self.candidate_lanes}: must be >= 0 (0: no bound) and '
                             f'< 65536')
        if not self.candidate_ticket_timeout_s > 0:
            raise ValueError(f'parameter candidate_ticket_timeout_s = {self.candidate_ticket_timeout_s}: must be > 0')
        if not 0 < self.service_retry_s <= self.service_timeout_s:
            raise ValueError(f'parameters service_retry_s = {self.service_retry_s} and service_timeout_s = '
                             f'{self.service_timeout_s}: need 0 < service_retry_s <= service_timeout_s')
        self.driver_timeouts(self.service_retry_s)
        if self.max_keyframes < 0:
            raise ValueError(f'parameter max_keyframes = {self.max_keyframes}: must be >= 0')
        for name in ('goal_file', 'keyframes_file'):
            path = getattr(self, name)
            if path and not pathlib.Path(path).is_file():
                raise ValueError(f'parameter {name} = {path!r}: no such file')
        return self
