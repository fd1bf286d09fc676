"""The one typed config of the TRL core: every constant of the paper, with the paper's value as default.

Paper references are to "Tendency RL" (../shared/paper/tendency-rl-paper.txt). Values the paper does not give
are marked "our choice" with the reason. `validate()` names the parameter and its allowed range on bad input.
"""
import dataclasses
import math

VARIANTS = ('trl', 'rcg', 'plain')
STEP_SIZE_MODES = ('administrator', 'fixed')
EASY_FRONTIERS = ('hardest', 'phase', 'goal')
WALK_ADAPTATIONS = ('run', 'share')
EXTENSION_WALKS = ('restart', 'carry')
CANDIDATE_STOPS = ('full', 'decided')
HINT_MAPPINGS = ('centered', 'sign')
REVISITED_TENDENCIES = ('zero', 'penalty')


@dataclasses.dataclass
class TRLConfig:
    # --- tendency reward (Sec. 4.1, Eq. 1-3)
    tendency_scale: float = 1e-3
    """lambda of Eq. 3, r(s) = lambda T(s) + r_f(s). Paper: 1e-3."""
    hint_mapping: str = 'centered'
    """How the classifier's P(success|O) becomes the hint T(O). 'centered': T = 2p - 1 in [-1, 1] (positive iff
    p > 0.5, and graded, so an unsure classifier gives a small hint). 'sign': T = +1 if p > 0.5 else -1.
    The paper says only "favorable -> positive hint, otherwise negative"; our choice: 'centered'."""
    kernel_sigma: float = 1.0
    """sigma of the revisit kernel, Eq. 1. Paper: 1."""
    kernel_delta: float = 0.0
    """delta of the revisit kernel, Eq. 1 (per-dimension squared difference below delta counts as 0). Paper: 0."""
    revisit_threshold: float = 0.9
    """A state is revisited when rho (Eq. 2) exceeds this; revisited states earn no tendency reward. Paper: 0.9."""
    revisit_window_fraction: float = 0.2
    """d, the number of recent frames of Eq. 2, as a fraction of the task's max episode steps. Paper: 20 %."""
    revisited_tendency: str = 'zero'
    """The tendency term of a revisited state. 'zero' (the paper's "revisited states do not provide any reward"):
    none. 'penalty' (our option): lambda T(s) where it is negative, none where positive, so that stalling still
    earns nothing on a favourable state (the paper's aim) and no longer escapes the negative hints of
    unfavourable ones. Why: with 'zero', walking into a wall (the same view again) earns 0 where moving on earns
    -lambda |T|, so a policy could learn to stall. Measured on maze40 (one seed, docs/results.md, 2026-12-25):
    it did not keep the policy from breaking (it broke sooner, at 0.97 M env steps)."""

    # --- phase administrator (Sec. 4.2, Eq. 4, Alg. 2)
    phase_size: int = 20
    """K, start states per phase. Paper: not given; our choice 20 (small enough for m rollouts per candidate)."""
    success_lower: float = 0.1
    """alpha: a candidate start state is kept only if alpha < SuccessRate. Paper: 0.1."""
    success_upper: float = 0.9
    """beta: a candidate start state is kept only if SuccessRate < beta. Paper: 0.9."""
    mastery_threshold: float = 0.8
    """A phase is mastered when the policy succeeds from at least this fraction of its start set. Paper: 80 %."""
    max_walk_steps: int = 20
    """x_max of Eq. 4, the most random-walk steps of one extension. Paper: not given; our choice 20, set it per
    task (config/<task>.yaml)."""
    success_rollouts: int = 10
    """m, rollouts of the current policy that measure SuccessRate(s_new). Paper: not given; our choice 10 (the
    0.1 / 0.9 bounds then mean "1 to 8 successes of 10" and can be told apart)."""
    step_size_mode: str = 'administrator'
    """'administrator': x_i from Eq. 4; 'fixed': x_i = fixed_step_size always (the ablation of Fig. 4)."""
    eq4_scaling: str = 'paper'
    """Eq. 4's sigmoid argument: 'paper' N_i - mean(N) (the paper's form, the default), or 'relative'
    (N_i - mean(N)) / mean(N): on raw episode counts the paper's form saturates (x_i is 1 or x_max as soon as N_i
    is a few episodes off the mean); the relative form grades it. The phase-admin experiment compares them."""
    fixed_step_size: int = 10
    """x_i when step_size_mode == 'fixed'."""
    candidate_budget: int = 10
    """Our choice (the paper is silent on candidates that keep failing the alpha/beta filter): at most
    candidate_budget * K random walks (measured candidates and duplicates together) make one new phase. Every K
    rejections in a row the walk length is adapted (halved when most rejected candidates were too hard, doubled
    up to easy_walk_limit * x_max when too easy). When the budget runs out the phase is returned partial if it
    holds at least
    min_phase_fraction * K states, and the extension fails with a clear status otherwise (the curriculum then trains
    on P_i again and retries)."""
    min_phase_fraction: float = 0.25
    """See candidate_budget."""
    walk_adaptation: str = 'run'
    """When the walk length of an extension changes (our choice, the paper is silent; see candidate_budget):
    'run' (the default): after K rejections in a row, halved when most were too hard, doubled when most were
    too easy (an accepted candidate begins the count again). 'share' (our option): after every K candidates
    judged, doubled when more than half of them were too easy, halved when more than half too hard. Why: on
    maze40 65-75 % of the candidates were too easy at every phase, yet an accepted one every few candidates
    kept the run from reaching K, so the walk stayed at Eq. 4's x_i."""
    candidate_batch: int = 1
    """Our option (not the paper's; 1, the default, is Alg. 2 as written: one candidate measured at a time):
    candidates walked and measured together, their m rollouts each handed out side by side across the workers'
    lanes, then judged in the order drawn, as one at a time would be (accepted until K; rejections counted and
    the walk length adapted). Why: with one candidate at a time, the lanes its m tickets do not fill train on
    P_i's idle starts, and the lanes of its quick successes wait for its slowest rollout (maze40, 16 lanes, m =
    10: an extension took 400-700k env steps, 30-53 % measuring, the rest idle training). A batch's walks all use
    the walk length in force when it was drawn; its candidates after the K-th accepted one are measured and
    dropped; one equal to an accepted state or to another of the batch is a duplicate and not measured. Choose it
    so that candidate_batch x m is at least the lanes (2 x 8 = 16: 2 at m = 10)."""
    candidate_stop: str = 'full'
    """Our option ('full', the default, is Alg. 2 as written: every candidate gets its m rollouts): 'decided' stops
    handing out a candidate's rollouts once its verdict is settled, that is once no outcome of the rollouts left
    can move it across alpha or beta (with s successes in n of m: s/m and (s + m - n)/m get the same verdict;
    m = 10: accepted at 2 successes and 2 failures, too hard at 9 failures, too easy at 9 successes). Every
    verdict is the one the m rollouts would give (an error rate of 0 against the literal rule); the rate kept is
    s/n, which lies between the two (so 'hardest' of easy_frontier may order by it differently). Rollouts
    already out when it settles run to their end. Why: failing rollouts run to candidate_max_steps, and an
    accepted candidate is settled after a few of them (maze40: 31 % fewer env steps a candidate, one seed)."""
    accept_easy_extension: bool = True
    """Our choice (the paper is silent): when K candidates in a row were too easy with the walk already at its
    longest (easy_walk_limit * x_max; and the extension has too few states in (alpha, beta)), the policy masters
    everything within that many steps of P_i and no longer walk can be tried; the extension stops there and the
    too-easy candidates (at least min_phase_fraction * K distinct ones, chosen by easy_frontier) form P_{i+1}
    (status 'easy'), so the frontier moves instead of spending the whole budget and failing. False: such an
    extension fails like any other."""
    easy_walk_limit: int = 4
    """Our choice: when K candidates in a row were too easy, the walk doubles, and may go past x_max up to
    easy_walk_limit * x_max steps. Why: Eq. 4 caps x_i at x_max, but a policy that generalises masters every
    start within x_max steps of P_i, and then Alg. 2's filter finds nothing in (alpha, beta) however long it
    tries: only a longer walk reaches starts of the right difficulty. 1: the walk never exceeds x_max."""
    extension_walk: str = 'restart'
    """Our option (the paper is silent; 'restart' is the default): the walk length an extension begins with.
    'restart': x_i of Eq. 4 every time (then adapted within the extension, see candidate_budget). 'carry': the
    longer of x_i and the length the previous extension ended with, so that an extension whose walks had to
    double to find candidates does not begin the doubling again (maze40: after phase 3 every extension began at
    x_i = 1, needed seven doublings of 20 rejections each to reach 80 steps and spent its budget first;
    docs/results.md). A resumed curriculum begins its next extension at x_i."""
    easy_frontier: str = 'hardest'
    """Our choice: which too-easy candidates form an 'easy' phase: 'hardest' (the lowest measured SuccessRate
    first, ties farthest from P_i), 'phase' (farthest from P_i: it let the frontier wander back towards the goal
    in an open room) or 'goal' (farthest from the goal: it led into dead ends in a maze). See
    PhaseAdministrator.easy_frontier."""
    probe_task_start_when_easy: bool = True
    """Our choice: after an 'easy' extension, measure SuccessRate at P_task (m rollouts each); when it is >= beta
    the policy already masters the task start and the next phase is P_task itself (source 'task'), which ends
    the loop. Without it a policy that generalises well wanders 'easy' phases until a walk lands on the start."""

    # --- keyframes (Sec. 4.3, Eq. 5, Alg. 3)
    keyframe_coverage: float = 0.3
    """Jump to keyframe set Q_j when J(P) > keyframe_coverage * K (Eq. 5). Paper: 0.3."""

    # --- the loop (Alg. 1)
    variant: str = 'trl'
    """'trl': tendency reward, no history; 'rcg': reverse curriculum generation (Florensa et al. 2017): old start
    states replayed alongside new ones, no tendency reward; 'plain': neither tendency nor history."""
    rcg_replay_fraction: float = 0.5
    """RCG: fraction of each phase's training start set drawn from all earlier phases' start states (Florensa et
    al. 2017 sample old starts alongside new ones; our choice 0.5, as in their code's default of one old start
    for each new one)."""
    previous_phase_replay: float = 0.0
    """Our option (0, the default, is TRL as the paper has it: P_i's training starts are P_i's alone): about this
    fraction of P_i's training start set is drawn from P_{i-1}'s states, the phase mastered before it (a fixed
    memory of K states, not RCG's growing history; 'trl' and 'plain'; a retry of P_i replays P_{i-1} too; a
    resumed run replays from its next phase on). Why: maze40's policy broke as a phase's training began, every
    lane starting from the new phase's states and failing for tens of thousands of env steps with no reward to
    pull it back (docs/results.md, 2026-12-25)."""
    task_match_threshold: float = 0.9
    """P_i meets P_task when some s in P_i and t in P_task have k(s, t) > this (exact equality for discrete
    states gives k = 1). Our choice: the revisit threshold of the paper, 0.9."""
    max_failed_extensions: int = 5
    """Stop with status 'failed' after this many failed extensions in a row (each one retrains on P_i first)."""
    max_phases: int = 1000
    """Stop with status 'failed' after this many phases (a bound, not a paper constant)."""
    seed: int = 0
    """Seed of every random choice of the curriculum (sampling, walks)."""

    def revisit_window(self, max_episode_steps: int) -> int:
        """d = 20 % of the task's max steps (at least 1 frame)."""
        if max_episode_steps <= 0:
            raise ValueError(f'max_episode_steps must be > 0, got {max_episode_steps}')
        return max(1, int(round(self.revisit_window_fraction * max_episode_steps)))

    def validate(self) -> 'TRLConfig':
        def need(cond, name, allowed):
            if not cond:
                raise ValueError(f'TRLConfig.{name} = {getattr(self, name)!r}: must be {allowed}')

        def finite(name):
            need(isinstance(getattr(self, name), (int, float)) and math.isfinite(getattr(self, name)),
                 name, 'a finite number')
        for name in ('tendency_scale', 'kernel_sigma', 'kernel_delta', 'revisit_threshold',
                     'revisit_window_fraction', 'success_lower', 'success_upper', 'mastery_threshold',
                     'keyframe_coverage', 'rcg_replay_fraction', 'task_match_threshold', 'min_phase_fraction'):
            finite(name)
        need(self.tendency_scale >= 0, 'tendency_scale', '>= 0 (lambda of Eq. 3)')
        need(self.hint_mapping in HINT_MAPPINGS, 'hint_mapping', f'one of {HINT_MAPPINGS}')
        need(self.kernel_sigma > 0, 'kernel_sigma', '> 0')
        need(self.kernel_delta >= 0, 'kernel_delta', '>= 0')
        need(0 < self.revisit_threshold <= 1, 'revisit_threshold', 'in (0, 1]')
        need(0 < self.revisit_window_fraction <= 1, 'revisit_window_fraction', 'in (0, 1]')
        need(isinstance(self.phase_size, int) and self.phase_size > 0, 'phase_size', 'an integer > 0 (K)')
        need(0 <= self.success_lower < 1, 'success_lower', 'in [0, 1) (alpha)')
        need(0 < self.success_upper <= 1, 'success_upper', 'in (0, 1] (beta)')
        if self.success_lower >= self.success_upper:
            raise ValueError(f'TRLConfig.success_lower (alpha = {self.success_lower}) must be < success_upper '
                             f'(beta = {self.success_upper})')
        need(0 < self.mastery_threshold <= 1, 'mastery_threshold', 'in (0, 1]')
        need(isinstance(self.max_walk_steps, int) and self.max_walk_steps >= 1, 'max_walk_steps',
             'an integer >= 1 (x_max)')
        need(isinstance(self.success_rollouts, int) and self.success_rollouts >= 1, 'success_rollouts',
             'an integer >= 1 (m)')
        need(self.step_size_mode in STEP_SIZE_MODES, 'step_size_mode', f'one of {STEP_SIZE_MODES}')
        need(isinstance(self.fixed_step_size, int) and self.fixed_step_size >= 1, 'fixed_step_size',
             'an integer >= 1')
        need(self.eq4_scaling in ('paper', 'relative'), 'eq4_scaling', "one of ('paper', 'relative')")
        need(isinstance(self.easy_walk_limit, int) and self.easy_walk_limit >= 1, 'easy_walk_limit',
             'an integer >= 1')
        need(self.easy_frontier in EASY_FRONTIERS, 'easy_frontier', f'one of {EASY_FRONTIERS}')
        need(self.extension_walk in EXTENSION_WALKS, 'extension_walk', f'one of {EXTENSION_WALKS}')
        need(self.revisited_tendency in REVISITED_TENDENCIES, 'revisited_tendency', f'one of {REVISITED_TENDENCIES}')
        need(self.candidate_stop in CANDIDATE_STOPS, 'candidate_stop', f'one of {CANDIDATE_STOPS}')
        need(isinstance(self.candidate_budget, int) and self.candidate_budget >= 1, 'candidate_budget',
             'an integer >= 1')
        need(0 < self.min_phase_fraction <= 1, 'min_phase_fraction', 'in (0, 1]')
        need(self.walk_adaptation in WALK_ADAPTATIONS, 'walk_adaptation', f'one of {WALK_ADAPTATIONS}')
        need(isinstance(self.candidate_batch, int) and self.candidate_batch >= 1, 'candidate_batch',
             'an integer >= 1 (1: one candidate at a time, Alg. 2 as written)')
        need(0 < self.keyframe_coverage <= 1, 'keyframe_coverage', 'in (0, 1]')
        need(self.variant in VARIANTS, 'variant', f'one of {VARIANTS}')
        need(0 <= self.rcg_replay_fraction < 1, 'rcg_replay_fraction', 'in [0, 1)')
        need(0 <= self.previous_phase_replay < 1, 'previous_phase_replay', 'in [0, 1)')
        need(0 < self.task_match_threshold <= 1, 'task_match_threshold', 'in (0, 1]')
        need(isinstance(self.max_failed_extensions, int) and self.max_failed_extensions >= 1,
             'max_failed_extensions', 'an integer >= 1')
        need(isinstance(self.max_phases, int) and self.max_phases >= 1, 'max_phases', 'an integer >= 1')
        return self

    @property
    def uses_tendency(self) -> bool:
        return self.variant == 'trl'

    @property
    def keeps_history(self) -> bool:
        return self.variant == 'rcg'
