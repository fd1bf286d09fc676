"""Eq. 4 and Alg. 2: step sizes for given N histories, the alpha/beta filter, de-duplication, the budget."""
import math

import numpy as np
import pytest

from trl_learning.phase_administrator import PhaseAdministrator, step_size
from trl_learning.trl_config import TRLConfig


def test_n_equal_to_the_mean_gives_half_of_x_max():
    assert step_size(10, 5, [5, 5]) == 5             # ceil(10 / (1 + e^0))


def test_n_above_the_mean_shortens_the_walk():
    assert step_size(10, 6, [4, 6]) == math.ceil(10 / (1 + math.e))      # = 3


def test_n_below_the_mean_lengthens_the_walk():
    assert step_size(10, 4, [5]) == math.ceil(10 / (1 + math.exp(-1)))   # = 8


def test_the_mean_is_over_all_earlier_phases():
    assert step_size(20, 3, [1, 2, 6]) == math.ceil(20 / (1 + math.exp(0)))  # mean 3


def test_first_phase_takes_the_sigmoid_midpoint():
    assert step_size(9, 123, []) == 5                # our documented choice: ceil(9 / 2)


def test_walk_is_at_least_one_step():
    assert step_size(10, 1e6, [0]) == 1
    assert step_size(10, -1e6, [0]) == 10


class ScriptedEnv:
    """random_walk returns the next scripted state and records the walk length asked for."""

    def __init__(self, states):
        self.states, self.walks = list(states), []

    def random_walk(self, state, steps, rng):
        self.walks.append(steps)
        return self.states.pop(0) if self.states else -1

    def state_vector(self, state):
        return np.array([float(state)])

    def goal_state(self):
        return 0


def _admin(**kw):
    return PhaseAdministrator(TRLConfig(**kw))


def test_filter_keeps_strictly_between_alpha_and_beta_and_drops_duplicates():
    rates = {1: 0.1, 2: 0.9, 3: 0.5, 4: 0.11, 5: 0.0, 6: 0.89}
    env = ScriptedEnv([1, 2, 3, 3, 4, 5, 6])
    ext = _admin(phase_size=3).extend([0], 5, [], env, lambda s, m: rates[s], np.random.default_rng(0))
    assert ext.states == [3, 4, 6] and ext.status == 'full'
    assert (ext.too_hard, ext.too_easy, ext.duplicates) == (2, 1, 1)  # 0.1 and 0.0; 0.9; the second 3


def test_success_rate_is_measured_with_m_rollouts():
    asked = []
    env = ScriptedEnv([1, 2])
    _admin(phase_size=2, success_rollouts=7).extend([0], 1, [], env, lambda s, m: asked.append(m) or 0.5,
                                                    np.random.default_rng(0))
    assert asked == [7, 7]


def test_all_too_hard_fails_within_the_budget_and_halves_the_walk():
    env = ScriptedEnv(range(1, 1000))
    ext = _admin(phase_size=4, candidate_budget=3, max_walk_steps=16).extend(
        [0], 1, [1], env, lambda s, m: 0.0, np.random.default_rng(0))
    assert ext.status == 'failed' and ext.states == [] and ext.candidates == 12
    assert ext.step_size == 8                              # Eq. 4 with N_i = mean
    assert env.walks == [8] * 4 + [4] * 4 + [2] * 4        # halved after every K rejections
    assert '0/4 states from 12 candidates' in ext.message and '12 too hard' in ext.message


def test_all_too_easy_doubles_the_walk_up_to_x_max():
    env = ScriptedEnv(range(1, 1000))
    ext = _admin(phase_size=2, candidate_budget=4, max_walk_steps=10, easy_walk_limit=1).extend(
        [0], 1, [1], env, lambda s, m: 1.0, np.random.default_rng(0))
    # K = 2 too easy in a row at x_max: everything within x_max is mastered, so the extension stops early and
    # the latest too-easy candidates become the next phase
    assert env.walks == [5, 5, 10, 10]
    assert ext.too_easy == 4 and ext.final_step_size == 10
    assert ext.status == 'easy' and ext.states == [4, 3] and 'all too easy at x = 10' in ext.message


def test_all_too_easy_walks_on_past_x_max_up_to_easy_walk_limit_times_it():
    env = ScriptedEnv(range(1, 1000))
    ext = _admin(phase_size=2, candidate_budget=5, max_walk_steps=10).extend(
        [0], 1, [1], env, lambda s, m: 1.0, np.random.default_rng(0))
    assert env.walks == [5, 5, 10, 10, 20, 20, 40, 40]  # doubled every K = 2 too easy, to 4 x x_max
    assert ext.status == 'easy' and ext.final_step_size == 40 and 'all too easy at x = 40' in ext.message
    rates = iter([1.0] * 6 + [0.5] * 2)  # too easy within 20 steps; at 40 steps the filter accepts
    ext = _admin(phase_size=2, candidate_budget=5, max_walk_steps=10).extend(
        [0], 1, [1], ScriptedEnv(range(1, 1000)), lambda s, m: next(rates), np.random.default_rng(0))
    assert ext.status == 'full' and ext.states == [7, 8] and ext.final_step_size == 40


def test_all_too_easy_fails_when_easy_extensions_are_off_or_some_were_too_hard():
    off = _admin(phase_size=2, candidate_budget=4, max_walk_steps=10, accept_easy_extension=False).extend(
        [0], 1, [1], ScriptedEnv(range(1, 1000)), lambda s, m: 1.0, np.random.default_rng(0))
    assert off.status == 'failed' and off.states == [] and off.candidates == 8  # the whole budget
    rates = iter([0.0, 1.0] * 100)  # a too-hard candidate in every run of K: not "everything is easy"
    mixed = _admin(phase_size=2, candidate_budget=4, max_walk_steps=10).extend(
        [0], 1, [1], ScriptedEnv(range(1, 1000)), lambda s, m: next(rates), np.random.default_rng(0))
    assert mixed.status == 'failed'


def test_a_partly_filled_phase_is_partial():
    rates = iter([0.5, 0.5] + [0.0] * 100)
    env = ScriptedEnv(range(1, 1000))
    ext = _admin(phase_size=8, candidate_budget=2, min_phase_fraction=0.25).extend(
        [0], 1, [], env, lambda s, m: next(rates), np.random.default_rng(0))
    assert ext.status == 'partial' and len(ext.states) == 2


def test_duplicates_use_up_the_budget():
    env = ScriptedEnv([7] * 1000)
    ext = _admin(phase_size=3, candidate_budget=2).extend([0], 1, [], env, lambda s, m: 0.5,
                                                          np.random.default_rng(0))
    assert ext.states == [7] and ext.duplicates == 5 and ext.status == 'partial'


def test_fixed_step_size_ablation():
    env = ScriptedEnv([1])
    ext = _admin(phase_size=1, step_size_mode='fixed', fixed_step_size=4).extend(
        [0], 100, [1], env, lambda s, m: 0.5, np.random.default_rng(0))
    assert ext.step_size == 4 and env.walks == [4]


def test_empty_phase_is_an_error():
    with pytest.raises(ValueError, match='current phase is empty'):
        _admin().extend([], 1, [], ScriptedEnv([]), lambda s, m: 0.5, np.random.default_rng(0))


# --- issue 17: Eq. 4's mean excludes N_i; the alpha/beta filter at its exact bounds

def test_the_mean_excludes_the_phase_s_own_n():
    # mean(N_1) = 10, z = 2: ceil(100 / (1 + e^2)) = 12; with N_i in the mean (11, z = 1) it would be 27
    assert step_size(100, 12, [10]) == 12
    assert step_size(100, 9, [10, 12]) == 89        # mean 11, z = -2: ceil(88.08)
    assert step_size(100, 11, [10, 12, 9]) == 34    # mean 31/3, z = 2/3: ceil(33.93)


def test_the_administrator_passes_n_i_and_the_earlier_ns_to_eq4():
    env = ScriptedEnv([1])
    ext = _admin(phase_size=1, max_walk_steps=100).extend([0], 12, [10], env, lambda s, m: 0.5,
                                                          np.random.default_rng(0))
    assert ext.step_size == 12 and env.walks == [12]


@pytest.mark.parametrize('alpha,beta', [(0.1, 0.9), (0.3, 0.7)])
def test_rates_exactly_at_alpha_or_beta_are_rejected(alpha, beta):
    # Alg. 2 (and TRLConfig): keep iff alpha < SuccessRate < beta, both strict. A rate of exactly alpha is too
    # hard, exactly beta too easy. Catches `<` -> `<=` on either bound, and bounds not taken from the config.
    rates = {1: alpha, 2: beta, 3: (alpha + beta) / 2}
    env = ScriptedEnv([1, 2, 3])
    ext = _admin(phase_size=1, success_lower=alpha, success_upper=beta).extend(
        [0], 5, [], env, lambda s, m: rates[s], np.random.default_rng(0))
    assert ext.states == [3] and ext.status == 'full'
    assert (ext.too_hard, ext.too_easy, ext.candidates) == (1, 1, 3)


def test_a_rate_exactly_at_alpha_counts_as_too_hard_for_the_walk_adaptation():
    # K rejections at exactly alpha are "too hard": the walk is halved (not doubled as for too easy ones)
    env = ScriptedEnv(range(1, 1000))
    ext = _admin(phase_size=2, candidate_budget=2, max_walk_steps=16).extend(
        [0], 1, [1], env, lambda s, m: 0.1, np.random.default_rng(0))
    assert env.walks == [8, 8, 4, 4] and ext.too_hard == 4 and ext.too_easy == 0


# --- the 'easy' frontier in an open room (issue: the curriculum drifted back and forth in a 24-step room) ------
_ROOM_MOVES = [(1, 0), (-1, 0), (0, 1), (0, -1)]


class _Room:
    """An open 13 x 13 room: the goal in one corner, the task start in the other, 24 steps apart."""

    w = 13

    def goal_state(self):
        return (0, 0)

    def task_start_states(self):
        return [(self.w - 1, self.w - 1)]

    def random_walk(self, s, steps, rng):
        r, c = s
        for _ in range(steps):
            dr, dc = _ROOM_MOVES[int(rng.integers(4))]
            r, c = min(self.w - 1, max(0, r + dr)), min(self.w - 1, max(0, c + dc))
        return (r, c)

    def sample_nearby(self, s, count, rng):
        return [self.random_walk(s, 2, rng) for _ in range(count)]

    def state_vector(self, s):
        return np.array(s, float)


class _Generalising:
    """A policy that masters every start up to 5 steps farther from the goal than the farthest start of the phase
    it trained last: every walk of x_max = 4 steps from P_i is too easy, so every extension is 'easy'; N_i is the
    same every phase, so Eq. 4 alone never changes anything."""

    def __init__(self):
        self.reach = 0

    def train_phase(self, starts, hint_fn, threshold):
        from trl_learning.curriculum_api import PhaseTraining
        self.reach = max(sum(s) for s in starts) + 5
        return PhaseTraining(iterations=20, mastered=True, episodes=[])

    def success_rate(self, s, rollouts):
        return 1.0 if sum(s) <= self.reach else 0.0


def test_in_an_open_room_longer_walks_reach_the_task_start_in_fewer_phases_and_wander_less():
    """Every walk of x_max = 4 steps from P_i is too easy, so Alg. 2's filter accepts nothing within x_max. The
    old rules (the walk capped at x_max, the too-easy candidates farthest from P_i form the next phase): the
    walks' strays point back towards the goal as often as away, the frontier goes backwards >= 5 times in 5 seeds
    and needs up to 36 phases. Farthest from the goal: it never goes back (<= 16 phases; but see the maze in
    docs/results.md). The walk allowed past x_max (easy_walk_limit 4, the default; this policy's SuccessRate is 0
    or 1, so 'hardest' ties everywhere and falls back to farthest from P_i): <= 9 phases, at most 2 steps back."""
    from trl_learning.trl_loop import run_curriculum
    phases, backwards, most = {}, {}, {}
    for name, kw in (('old', dict(easy_walk_limit=1, easy_frontier='phase')),
                     ('outward', dict(easy_walk_limit=1, easy_frontier='goal')), ('default', {})):
        phases[name] = backwards[name] = most[name] = 0
        for seed in range(5):
            cfg = TRLConfig(variant='plain', phase_size=10, max_walk_steps=4, seed=seed, max_phases=60, **kw)
            result = run_curriculum(_Room(), _Generalising(), cfg, record_states=True)
            assert result.status == 'done'
            reach = [max(sum(s) for s in p.states) for p in result.phases]
            phases[name] += len(result.phases)
            most[name] = max(most[name], len(result.phases))
            backwards[name] += sum(b < a for a, b in zip(reach, reach[1:]))
    assert backwards['old'] >= 5 and backwards['outward'] == 0 and backwards['default'] <= 2, backwards
    assert most['outward'] <= 16 and most['default'] <= 9, most
    assert phases['default'] < 0.5 * phases['old'], phases
    with pytest.raises(ValueError, match="easy_frontier = 'far'"):
        TRLConfig(easy_frontier='far').validate()
    with pytest.raises(ValueError, match='easy_walk_limit = 0'):
        TRLConfig(easy_walk_limit=0).validate()


def test_an_easy_phase_takes_the_least_sure_of_the_too_easy_starts_first():
    """easy_frontier 'hardest': the lowest measured SuccessRate first (all of them >= beta), ties farthest
    from P_i; 'phase' ignores the rates."""
    rates = [1.0, 0.95, 1.0, 0.9]
    for frontier, expected in (('hardest', [4, 2]), ('phase', [4, 3])):
        it = iter(rates)
        ext = _admin(phase_size=2, candidate_budget=2, max_walk_steps=10, easy_walk_limit=1,
                     easy_frontier=frontier).extend([0], 1, [1], ScriptedEnv(range(1, 1000)),
                                                    lambda s, m: next(it), np.random.default_rng(0))
        assert ext.status == 'easy' and ext.states == expected, frontier


def test_eq4_relative_scaling_grades_x_where_the_paper_form_saturates():
    """Raw episode counts: N_i = 300 against a mean of 200 is 1 / (1 + e^100) in the paper's form (x = 1) and
    1 / (1 + e^0.5) relative to the mean (x = ceil(20 * 0.3775) = 8); equal N's give x_max / 2 either way."""
    assert step_size(20, 300, [200]) == 1 and step_size(20, 100, [200]) == 20
    assert step_size(20, 300, [200], 'relative') == math.ceil(20 / (1 + math.exp(0.5))) == 8
    assert step_size(20, 100, [200], 'relative') == math.ceil(20 / (1 + math.exp(-0.5))) == 13
    assert step_size(20, 5, [5], 'relative') == step_size(20, 5, [5]) == 10
    assert step_size(20, 3, [0.5], 'relative') == math.ceil(20 / (1 + math.exp(2.5)))  # mean < 1: z / 1
    assert _admin(max_walk_steps=20, eq4_scaling='relative').step_size_for(300, [200]) == 8
    with pytest.raises(ValueError, match="eq4_scaling = 'log'"):
        TRLConfig(eq4_scaling='log').validate()
    with pytest.raises(ValueError, match="scaling 'log'"):
        step_size(20, 1, [1], 'log')


@pytest.mark.parametrize('rule,previous,first', [('carry', 40, 40),    # longer than x_i: begins there
                                                 ('carry', 3, 5),      # shorter: x_i
                                                 ('carry', 500, 40),   # never past the longest walk
                                                 ('restart', 40, 5)])  # the default: x_i, as Alg. 2
def test_extension_walk_carry_begins_where_the_previous_extension_ended(rule, previous, first):
    env = ScriptedEnv(range(1, 1000))
    ext = _admin(phase_size=2, candidate_budget=1, max_walk_steps=10, extension_walk=rule).extend(
        [0], 1, [1], env, lambda s, m: 0.5, np.random.default_rng(0), previous_walk=previous)
    assert ext.step_size == 5 and env.walks[0] == first


def test_an_unknown_extension_walk_is_refused_naming_the_choices():
    with pytest.raises(ValueError, match="extension_walk = 'far': must be one of \\('restart', 'carry'\\)"):
        TRLConfig(extension_walk='far').validate()


def _batched(calls, rates):
    """success_rates for the administrator: records each batch, answers from `rates`."""
    def success_rates(states, m):
        calls.append(list(states))
        return [rates[s] for s in states]
    return success_rates


def test_candidate_batch_measures_candidates_side_by_side_and_judges_them_in_the_order_drawn():
    rates = {1: 0.0, 2: 0.5, 3: 1.0, 4: 0.5, 5: 0.5, 6: 0.5}
    calls = []
    ext = _admin(phase_size=3, candidate_batch=3).extend(
        [0], 5, [], ScriptedEnv([1, 2, 3, 4, 5, 6]), None, np.random.default_rng(0),
        success_rates=_batched(calls, rates))
    assert calls == [[1, 2, 3], [4, 5, 6]]
    # 5 accepted K = 3 with 6 still measured: it is dropped and not counted
    assert ext.states == [2, 4, 5] and (ext.candidates, ext.too_hard, ext.too_easy) == (5, 1, 1)


def test_a_batch_holds_no_duplicate_and_one_candidate_at_a_time_is_alg_2():
    calls = []
    ext = _admin(phase_size=2, candidate_batch=3).extend(
        [0], 5, [], ScriptedEnv([1, 1, 2, 3]), None, np.random.default_rng(0),
        success_rates=_batched(calls, {1: 0.5, 2: 0.5, 3: 0.5}))
    assert calls == [[1, 2, 3]] and ext.duplicates == 1 and ext.states == [1, 2]
    one = []
    sequential = _admin(phase_size=2).extend(
        [0], 5, [], ScriptedEnv([1, 2, 3]), None, np.random.default_rng(0),
        success_rates=_batched(one, {1: 0.0, 2: 0.5, 3: 0.5}))
    assert one == [[1], [2], [3]] and sequential.states == [2, 3]


def test_a_batch_is_walked_with_the_walk_length_in_force_when_it_was_drawn():
    """K = 2 too easy in a row double the walk; the batch drawn before that keeps its walks' length."""
    env = ScriptedEnv(range(1, 100))
    _admin(phase_size=2, candidate_batch=3, candidate_budget=3, max_walk_steps=10, easy_walk_limit=4).extend(
        [0], 1, [1], env, None, np.random.default_rng(0), success_rates=lambda states, m: [1.0] * len(states))
    assert env.walks == [5, 5, 5, 10, 10, 10]


def test_candidate_batch_must_be_a_positive_integer():
    with pytest.raises(ValueError, match='candidate_batch = 0: must be an integer >= 1'):
        TRLConfig(candidate_batch=0).validate()


@pytest.mark.parametrize('rule,walks', [('run', [5] * 8), ('share', [5, 5, 5, 5, 10, 10, 10, 10])])
def test_walk_adaptation_share_doubles_when_most_of_k_candidates_were_too_easy(rule, walks):
    """K = 4; three of every four candidates too easy, one accepted among them: 'run' (K rejections in a row)
    never adapts, 'share' doubles the walk after the first four."""
    rates = dict(enumerate([1.0, 0.5, 1.0, 1.0] * 2, start=1))
    env = ScriptedEnv(range(1, 9))
    _admin(phase_size=4, candidate_budget=2, max_walk_steps=10, walk_adaptation=rule).extend(
        [0], 1, [1], env, lambda s, m: rates[s], np.random.default_rng(0))
    assert env.walks == walks


def test_walk_adaptation_share_halves_when_most_were_too_hard_and_an_unknown_rule_is_refused():
    env = ScriptedEnv(range(1, 9))
    _admin(phase_size=4, candidate_budget=2, max_walk_steps=10, walk_adaptation='share').extend(
        [0], 1, [1], env, lambda s, m: 0.0 if s % 4 else 0.5, np.random.default_rng(0))
    assert env.walks == [5, 5, 5, 5, 2, 2, 2, 2]
    with pytest.raises(ValueError, match="walk_adaptation = 'window': must be one of \\('run', 'share'\\)"):
        TRLConfig(walk_adaptation='window').validate()


def _curtailed(admin, outcomes):
    """The verdict and the rollouts spent when candidate_stop 'decided' stops at the first settled count."""
    for n in range(1, len(outcomes) + 1):
        s = sum(outcomes[:n])
        if admin.settled(s, n):
            return admin.verdict(s / n), n
    raise AssertionError('not settled after all m rollouts')


@pytest.mark.parametrize('m', [1, 5, 10, 12])
def test_a_stopped_candidates_verdict_is_the_m_rollouts_verdict_for_every_sequence_of_outcomes(m):
    """candidate_stop 'decided' has an error rate of 0 against Alg. 2's m rollouts: all 2^m sequences."""
    admin = _admin(success_rollouts=m)
    for bits in range(1 << m):
        outcomes = [bool(bits >> k & 1) for k in range(m)]
        verdict, _ = _curtailed(admin, outcomes)
        assert verdict == admin.verdict(sum(outcomes) / m), outcomes
    if m == 10:  # accepted at 2 successes and 2 failures (2/10 > alpha, 8/10 < beta), not at 1 and 3
        assert admin.settled(2, 4) and not admin.settled(1, 4) and admin.settled(0, 9) and admin.settled(9, 9)


@pytest.mark.parametrize('p', [0.03, 0.3, 0.6, 0.97])
def test_bernoulli_candidates_of_known_p_are_judged_at_the_binomial_rates_with_fewer_rollouts(p):
    """Seeded Bernoulli(p) candidates, m = 10: accepted as often as P(2 <= Binomial(10, p) <= 8) says (within
    4 standard errors), each verdict the full m's, and fewer rollouts spent where p is inside (alpha, beta)."""
    admin, rng, n = _admin(success_rollouts=10), np.random.default_rng(7), 4000
    accepted, spent = 0, 0
    for _ in range(n):
        outcomes = list(rng.random(10) < p)
        verdict, used = _curtailed(admin, outcomes)
        assert verdict == admin.verdict(sum(outcomes) / 10)
        accepted += verdict == 'accepted'
        spent += used
    expected = sum(math.comb(10, k) * p ** k * (1 - p) ** (10 - k) for k in range(2, 9))
    assert abs(accepted / n - expected) < 4 * math.sqrt(expected * (1 - expected) / n) + 1e-9
    assert spent / n <= 10 and (spent / n < 7 if 0.1 < p < 0.9 else True)


def test_candidate_stop_decided_hands_the_administrators_settled_test_to_the_trainer():
    asked = []

    def rates(states, m, decided=None):
        asked.append(decided)
        return [0.5] * len(states)
    for stop in ('full', 'decided'):
        admin = _admin(phase_size=1, candidate_stop=stop)
        admin.extend([0], 1, [], ScriptedEnv([1]), None, np.random.default_rng(0), success_rates=rates)
    assert asked[0] is None and asked[1] is not None and asked[1](2, 4) and not asked[1](1, 4)
    with pytest.raises(ValueError, match='candidate_stop'):
        TRLConfig(candidate_stop='early').validate()
