"""Tests that kill mutants which survived scripts/mutation_test.sh (mutmut) on the TRL core: each one states a
property the other tests left open. The mutant each test was checked against is named in its docstring."""
import dataclasses

import numpy as np
import pytest
import torch

from test_a3c_glue import CASES, LOGITS, VALUES, TableNet, _one_rollout, config, ids_of, make_worker, obs
from test_variant_wiring import K, X_MAX, CountdownChain, RecordingTrainer, _eq4
from trl_common.task_types import Step
from trl_learning.trl_config import TRLConfig
from trl_learning.trl_loop import ResumePoint, meets, run_curriculum


@pytest.mark.parametrize('gae_lambda', [1.0, 0.5])
def test_the_a3c_loss_is_in_the_models_float32(monkeypatch, gae_lambda):
    """The advantages and returns enter the loss as float32 tensors, like the network's outputs: a float64 array
    left as it is (torch.as_tensor without dtype) would turn the loss, and so the backward pass, into float64.
    Kills a3c Worker.loss mutants 75, 77 (advantages) and 84, 86 (returns)."""
    for case in sorted(CASES):
        w, r, _, _ = _one_rollout(monkeypatch, case, 'custom', gae_lambda=gae_lambda)
        loss = w.loss(r, w.rewards(r))
        assert loss.dtype == torch.float32 and loss.dim() == 0


# --- returns.py ---------------------------------------------------------------------------------------------

def test_integer_rewards_give_float_returns():
    """Task rewards may come as ints (a list of 0 / 1): the returns are still exact floats, not truncated into an
    int array. Kills returns._check mutants 3, 5 (rewards / values left in their own dtype)."""
    from trl_learning.returns import gae, n_step_returns
    out = n_step_returns([1, 1, 1], [0, 0, 0], [0, 0, 0], [False, False, True], [False] * 3, gamma=0.5)
    assert out.dtype == np.float64 and out.tolist() == [1.75, 1.5, 1.0]
    adv = gae([1, 0], [0, 0], [1, 1], [False, False], [False, False], gamma=0.5, lam=0.5)
    assert adv.dtype == np.float64 and adv.tolist() == pytest.approx([1.5 + 0.25 * 0.5, 0.5])


def test_flags_may_be_given_as_zero_one_numbers():
    """terminated / truncated given as 0.0 / 1.0 (a stored float array) mean what the bools mean. Kills returns._check
    mutants 8, 10 (flags not turned into bools: `&` of two float arrays raises)."""
    from trl_learning.returns import gae, n_step_returns
    out = n_step_returns([1.0, 1.0, 1.0], [0.0] * 3, [9.0, 9.0, 9.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0], gamma=0.5)
    assert out.tolist() == [1.75, 1.5, 1.0]
    adv = gae([1.0, 0.0], [0.5, 0.2], [0.3, 0.4], [0.0, 0.0], [1.0, 0.0], gamma=0.9, lam=0.5)
    assert adv == pytest.approx([1.0 + 0.9 * 0.3 - 0.5, 0.9 * 0.4 - 0.2])


# --- a3c.Worker.rollout -------------------------------------------------------------------------------------

class TermsEnv:
    """reset -> obs(0); step t -> obs(t) with the reward terms terms[t-1]; never ends by itself."""

    def __init__(self, terms):
        self.terms, self.t = terms, 0

    def reset_to(self, start):
        self.t = 0
        return obs(0)

    def step(self, action):
        self.t += 1
        return Step(obs(self.t), dict(self.terms[self.t - 1]), terminated=False, truncated=False)


def test_the_rollout_keeps_the_task_term_alone_when_the_env_reports_others(monkeypatch):
    """r_f is the 'task' term of Step.reward_terms, not their sum. Kills a3c Worker.rollout mutants 41, 45, 46
    (another key looked up: the default, the sum of every term, is taken instead)."""
    terms = [{'task': 0.5, 'bonus': 2.0}, {'task': -1.0, 'bonus': 0.25}]
    w = make_worker(monkeypatch, TermsEnv(terms), config(t_max=2), TableNet(LOGITS, VALUES))
    assert w.rollout().task_rewards == [0.5, -1.0]


def test_without_a_task_term_the_task_reward_is_the_steps_reward(monkeypatch):
    """An env that names its terms otherwise: the task reward is Step.reward (their sum). Kills a3c Worker.rollout
    mutants 42, 44 (no default: float(None) raises)."""
    terms = [{'goal': 1.0, 'step': -0.25}, {'goal': 0.0, 'step': -0.25}]
    w = make_worker(monkeypatch, TermsEnv(terms), config(t_max=2), TableNet(LOGITS, VALUES))
    assert w.rollout().task_rewards == [0.75, -0.25]


def test_the_rollout_counts_steps_and_keeps_the_episodes_observations_for_a_hook(monkeypatch):
    """A hook that needs observations gets the reset frame, then every observation a step produced; total_steps
    counts every step of every rollout. Kills a3c Worker.rollout mutants 49 (None kept instead of the
    observation), 54, 55, 56 (total_steps set to 1 / counted down / by 2)."""
    from trl_learning.start_tickets import EpisodeSink

    class Keep(EpisodeSink):
        needs_observations = True

    w = make_worker(monkeypatch, TermsEnv([{'task': 0.0}] * 7), config(t_max=3), TableNet(LOGITS, VALUES))
    w.hook = Keep()
    w.rollout()
    w.rollout()
    assert w.total_steps == 6 and w.episode_steps == 6
    assert ids_of(w.episode_observations) == [0, 1, 2, 3, 4, 5, 6]


# --- keyframes.KeyframeScheme.jump --------------------------------------------------------------------------

def test_an_empty_phase_jumps_nowhere_and_jumps_are_counted():
    """An empty phase covers nothing (None, without computing J of no states); each jump adds one to `jumps`.
    Kills keyframes KeyframeScheme.jump mutants 1 (`or` -> `and`: J of an empty phase raises) and 10
    (jumps = 1 instead of += 1), KeyframeScheme.__init__ 45, 46, 47 (last_jump_index not -1 before any jump)."""
    from test_keyframes import DIMS, VectorEnv, _phase
    from trl_learning.keyframes import KeyframeScheme
    from trl_learning.trl_config import TRLConfig
    k = 4
    keys = [np.zeros(DIMS), np.full(DIMS, 1000.0)]
    scheme = KeyframeScheme(keys, VectorEnv(), TRLConfig(phase_size=k), np.random.default_rng(0))
    assert scheme.jump([]) is None and scheme.jumps == 0 and len(scheme.remaining) == 2
    assert scheme.last_jump_index == -1
    first, second = scheme.remaining
    assert scheme.jump(_phase(first, 2, k)) is first and scheme.jumps == 1 and scheme.last_jump_index == 0
    assert scheme.jump(_phase(second, 2, k)) is second and scheme.jumps == 2 and scheme.last_jump_index == 0
    assert scheme.jump(_phase(second, 2, k)) is None and scheme.jumps == 2


def test_a_keyframe_whose_vector_is_not_numbers_is_refused_by_index():
    """env.state_vector of a key that is not a state of the task (here: text) is refused with the key's index.
    Kills keyframes KeyframeScheme.__init__ mutants 14, 16 (no float conversion: a TypeError from isfinite
    instead) and 18 (the message lost)."""
    from test_keyframes import DIMS, VectorEnv
    from trl_learning.keyframes import KeyframeScheme
    from trl_learning.trl_config import TRLConfig

    class TextEnv(VectorEnv):
        def state_vector(self, state):
            return ['not', 'a', 'state'] if isinstance(state, str) else super().state_vector(state)

    with pytest.raises(ValueError, match=r'^keyframes\[1\]: not a state of this task'):
        KeyframeScheme([np.zeros(DIMS), 'door'], TextEnv(), TRLConfig(phase_size=2), np.random.default_rng(0))


# --- phase_administrator.step_size --------------------------------------------------------------------------

def test_a_walk_of_at_most_one_step_is_allowed():
    """x_max = 1 is valid (the smallest walk): Eq. 4 gives 1 whatever N_i. Kills phase_administrator.step_size
    mutants 1, 2 (`x_max < 1` -> `<= 1`, `< 2`) and 3 (the message lost)."""
    from trl_learning.phase_administrator import step_size
    assert step_size(1, 5.0, []) == 1 and step_size(1, 0.0, [100.0]) == 1 and step_size(1, 1e6, [0.0]) == 1
    with pytest.raises(ValueError, match='x_max'):
        step_size(0, 5.0, [])


# --- kernel.py ----------------------------------------------------------------------------------------------

def test_kernel_matrix_refuses_vectors_of_different_lengths():
    """Kills kernel.kernel_matrix mutants on the length check (`!=` -> `==`, shape[2], the message lost)."""
    from trl_learning.kernel import kernel_matrix
    with pytest.raises(ValueError, match=r'^kernel_matrix: vectors of length 2 and 3$'):
        kernel_matrix(np.zeros((4, 2)), np.zeros((5, 3)))
    assert kernel_matrix(np.zeros((4, 2)), np.ones((5, 2))).shape == (4, 5)


def test_revisit_window_of_one_frame_is_the_smallest():
    """d = 1 is allowed (compare with the previous frame only); d = 0 is refused with its value. Kills
    kernel RevisitDetector.__init__ mutants `window < 2`, `window <= 1` and the message lost; and the
    observe() message mutants (shape[1], None)."""
    from trl_learning.kernel import RevisitDetector
    with pytest.raises(ValueError, match=r'^RevisitDetector: window d must be >= 1, got 0$'):
        RevisitDetector(0)
    det = RevisitDetector(1)
    a, b = np.zeros(2), np.ones(2)
    assert [det.observe(x) for x in (a, a, b, a, a)] == [False, True, False, False, True]
    with pytest.raises(ValueError, match=r'^RevisitDetector: observation of 3 values, window holds 2$'):
        det.observe(np.zeros(3))


# --- hybrid_reward.py ---------------------------------------------------------------------------------------

def test_integer_task_rewards_give_float_terms():
    """Task rewards given as ints: the terms are float64 (no int array that would later truncate a sum). Kills
    hybrid_reward HybridReward.shape mutants 3, 5 (task left in its own dtype)."""
    from trl_learning.hybrid_reward import HybridReward
    from trl_learning.trl_config import TRLConfig
    terms = HybridReward(TRLConfig(variant='plain'), 50).shape([np.zeros(2), np.ones(2)], [0, 1])
    assert terms.task.dtype == np.float64 and terms.total.dtype == np.float64
    assert terms.total.tolist() == [0.0, 1.0] and terms.tendency.tolist() == [0.0, 0.0]


def test_an_empty_segment_asks_no_hint_and_gives_bool_revisits():
    """A rollout segment of no steps: no hint_fn call, empty terms, `revisited` still a bool array (the worker
    counts hinted steps with ~revisited). Kills hybrid_reward HybridReward.shape mutants 12, 14 (revisited
    dtype left to numpy: float for an empty list) and 19 (`and len(obs)` -> `or`: the hint_fn called for none)."""
    from trl_learning.hybrid_reward import HybridReward
    from trl_learning.trl_config import TRLConfig

    def never(batch):
        raise AssertionError('hint_fn called for an empty segment')
    shaper = HybridReward(TRLConfig(), 50, hint_fn=never)
    shaper.start_episode(np.zeros(2))
    terms = shaper.shape(np.zeros((0, 2)), [])
    assert terms.revisited.dtype == bool and (~terms.revisited).sum() == 0
    assert terms.total.shape == (0,) and terms.total.dtype == np.float64


# --- trl_loop.run_curriculum ---------------------------------------------------------------------------------
# Scripted runs on test_variant_wiring's countdown chain (every walk lands on the next cell of a countdown, so
# each phase's start set is known in advance) and its recording trainer (N_i from a script, SuccessRate 0.5).

FAR = [5000, 9, 6000]  # keyframes: Q_j = SampleNearby(s_kj) = [s_kj + 1 .. s_kj + K]; only Q_1 = [10 .. 13] is near


class WideChain(CountdownChain):
    """The countdown chain with 3-D state vectors (s, s, s): two different cells have k = e^-3 ~ 0.05, so a phase
    covers Q_j (J > 0.3 K = 1.2, Eq. 5) only when it shares >= 2 states with it. (With 1-D vectors k >= e^-1 > 0.3
    for any two states, and every keyframe set is covered by every phase.)"""

    def state_vector(self, state):
        return np.full(3, float(state))


def _loop(countdown, keyframes=None, iterations=(), rate_fn=None, resume=None, updates=None, tendency=None, env=None,
          **kw):
    cfg = TRLConfig(phase_size=K, max_walk_steps=X_MAX, seed=0, **{'variant': 'plain', 'max_phases': 50, **kw})
    trainer = RecordingTrainer(iterations, rate_fn=rate_fn)
    starts, records, points = [], [], []
    result = run_curriculum(env or WideChain(countdown), trainer, cfg, tendency=tendency, keyframes=keyframes,
                            record_states=True,
                            on_phase=records.append, on_phase_start=starts.append, on_checkpoint=points.append,
                            resume=resume, keyframe_updates=updates)
    return result, starts, records, points


def _starts(starts):
    return [(s.index, s.source, s.step_size, s.size, s.keyframe_jumps, s.keyframes_left, s.states) for s in starts]


def _points(points):
    return [(p.phases_done, p.current, p.n_i, p.earlier_n, p.keyframes_used, p.failures) for p in points]


def test_meets_uses_the_kernel_delta():
    """P_i meets P_task by Eq. 1 with the configured delta: with delta = 0.5 a distance of 0.5 (squared 0.25)
    counts as 0, k = 1 > 0.9; with delta = 0, k = e^-0.25 = 0.78. Kills trl_loop.meets mutant 9 (delta dropped)."""
    assert meets(np.array([[0.5]]), np.array([[0.0]]), TRLConfig(kernel_delta=0.5))
    assert not meets(np.array([[0.5]]), np.array([[0.0]]), TRLConfig(kernel_delta=0.0))


def test_the_loop_s_refusals_say_exactly_what_is_wrong():
    """Kills run_curriculum mutants 5 (the tendency message altered) and 213, 214, 215 (the empty-resume message
    lost or altered)."""
    cfg = TRLConfig(phase_size=K, max_walk_steps=X_MAX)
    with pytest.raises(ValueError, match=r"^variant 'trl' needs a tendency classifier$"):
        run_curriculum(WideChain(3), RecordingTrainer([]), cfg)
    with pytest.raises(ValueError, match=r'^resume: the saved phase holds no start states$'):
        run_curriculum(WideChain(3), RecordingTrainer([]), dataclasses.replace(cfg, variant='plain'),
                       resume=ResumePoint(2, [], 7.0, [6.0], []))


def test_a_resume_naming_unknown_keyframe_sets_names_the_highest():
    """The used sets are checked from the highest index down: of several unknown ones the error names the
    highest. Kills run_curriculum mutants 37, 38 (ascending order: it names 3). Only this message tells the
    orders apart: the removal itself looks each set up by its id, in any order."""
    cfg = TRLConfig(variant='plain', phase_size=K, max_walk_steps=X_MAX)
    with pytest.raises(ValueError, match=r'^resume: keyframe set 4 does not exist \(1 sets\)$'):
        run_curriculum(WideChain(3), RecordingTrainer([]), cfg, keyframes=[9],
                       resume=ResumePoint(2, [12], 10.0, [5.0], [3, 4]))


def test_phase_starts_records_and_checkpoints_of_a_run_with_a_keyframe_jump():
    """By hand: P_1 = [1001 .. 1004]; P_2 = the walks 15 .. 12 (x = ceil(100 / 2) = 50, every N = 1); P_2 shares
    12, 13 with Q_1 = [10 .. 13]: jump (J = 2 + 2 e^-3 > 1.2); then walks 11 .. 0 in three extensions; P_6 holds 0.
    Every field of every PhaseStart, PhaseRecord, ResumePoint and of the result. Kills run_curriculum mutants
    96-101, 103-109, 112 (PhaseStart fields), 135 (mastered None), 155 (tendency_held 1 without a classifier),
    168 (on_phase(None)), 171 (used keyframe sets inverted), 285, 291 (a keyframe phase's x not 0), 294 (the loop
    ends after a jump), 382, 387 (the 'done' message)."""
    result, starts, records, points = _loop(15, keyframes=FAR)
    sets = [[1001, 1002, 1003, 1004], [15, 14, 13, 12], [10, 11, 12, 13], [11, 10, 9, 8], [7, 6, 5, 4], [3, 2, 1, 0]]
    sources = ['goal', 'extension', 'keyframe', 'extension', 'extension', 'extension']
    xs = [0, 50, 0, 50, 50, 50]
    jumps, left = [0, 0, 1, 1, 1, 1], [3, 3, 2, 2, 2, 2]
    assert _starts(starts) == [(i + 1, sources[i], xs[i], K, jumps[i], left[i], sets[i]) for i in range(6)]
    assert records == result.phases and len(records) == 6
    assert [(p.index, p.source, p.size, p.step_size, p.iterations, p.training_starts, p.history_size,
             p.tendency_held, p.states) for p in records] == \
           [(i + 1, sources[i], K, xs[i], 1, K, 0, 0, sets[i]) for i in range(6)]
    assert all(p.mastered is True for p in records)
    assert [p.extension.step_size for p in records if p.source == 'extension'] == [50, 50, 50, 50]
    assert _points(points) == [(i + 1, sets[i], 1.0, [1.0] * i, [] if i < 2 else [1], 0) for i in range(6)]
    assert (result.status, result.message, result.keyframe_jumps, result.final_phase) == \
           ('done', 'P_6 meets P_task', 1, [3, 2, 1, 0])


@pytest.mark.parametrize('keyframes', [None, FAR])
def test_max_phases_stops_after_exactly_that_many_phases(keyframes):
    """max_phases = 4 on a chain that needs 6 phases: four are trained, then 'failed' with P_4 as the last phase.
    Kills run_curriculum mutants 233 (`>`: a fifth phase, which meets P_task), 234-249 (the result's fields),
    110, 111, 113, 114 (PhaseStart without keyframes: no scheme, 0 jumps, 0 sets left)."""
    result, starts, records, _ = _loop(15, keyframes=keyframes, max_phases=4)
    last = [7, 6, 5, 4] if keyframes is None else [11, 10, 9, 8]
    assert (result.status, result.message) == ('failed', 'max_phases = 4 reached before P_task')
    assert result.phases == records and len(records) == 4 and records[-1].states == last
    assert result.final_phase == last
    if keyframes is None:
        assert result.keyframe_jumps == 0
        assert [(s.keyframe_jumps, s.keyframes_left) for s in starts] == [(0, 0)] * 4
    else:
        assert result.keyframe_jumps == 1 and [p.source for p in records][2] == 'keyframe'
        assert [(s.keyframe_jumps, s.keyframes_left) for s in starts] == [(0, 3), (0, 3), (1, 2), (1, 2)]


def test_failed_extensions_count_in_a_row_and_reach_the_checkpoints():
    """Extensions 1 and 3 find states (SuccessRate 0.5), 2, 4 and 5 only too-hard ones (0): fail, retry, succeed
    (the count starts again), fail, retry, fail: the second failure in a row ends the run. N = 10, 12, 3, 9, 4, so
    N_2 = 12 + 3 = 15 after its retry, N_3 = 9 + 4 = 13; x by Eq. 4: 50, 12 (N = 12 after 10), 1 (15 after 10),
    98 (9 after mean(10, 15)). Kills run_curriculum mutants 178, 184 (ResumePoint.failures lost), 334, 335, 339
    (a retry's x and extension), 342, 343 (N_i not summed), 345, 346 (the count not reset to 0), 315-326, 328-330
    (fields of the 'failed' result)."""
    def rate(trainer, state):
        return 0.5 if len(trainer.calls) in (1, 3) else 0.0
    result, starts, records, points = _loop(500, iterations=[10, 12, 3, 9, 4], rate_fn=rate,
                                            max_failed_extensions=2)
    assert [p.source for p in records] == ['goal', 'extension', 'retry', 'extension', 'retry']
    assert [p.step_size for p in records] == [0, 50, 12, 1, 98] == [s.step_size for s in starts]
    assert [_eq4(12, [10]), _eq4(15, [10]), _eq4(9, [10, 15]), _eq4(13, [10, 15])] == [12, 1, 98, 38]
    assert [p.extension.status for p in records[2::2]] == ['failed', 'failed']
    assert [p.extension.step_size for p in records[2::2]] == [12, 98]
    p2, p3 = [500, 499, 498, 497], [456, 455, 454, 453]  # 40 walks (candidate_budget * K) between them
    assert _points(points) == [(1, [1001, 1002, 1003, 1004], 10.0, [], [], 0), (2, p2, 12.0, [10.0], [], 0),
                               (3, p2, 15.0, [10.0], [], 1), (4, p3, 9.0, [10.0, 15.0], [], 0),
                               (5, p3, 13.0, [10.0, 15.0], [], 1)]
    assert result.status == 'failed' and result.phases == records
    assert result.message.startswith('2 extensions in a row failed the alpha/beta filter; '
                                     'last: 0/4 states from 40 candidates (x_i = 38,')
    assert (result.keyframe_jumps, result.final_phase) == (0, p3)


def test_failed_extensions_after_a_keyframe_jump_report_the_jump():
    """P_1 = [1001 .. 1004] covers Q = [1000 .. 1003] (keyframe 999): jump; then every candidate is too hard.
    Kills run_curriculum mutants 327, 318, 323 (the 'failed' result's keyframe_jumps)."""
    result, *_ = _loop(500, keyframes=[999], rate_fn=lambda trainer, state: 0.0, max_failed_extensions=2)
    assert [p.source for p in result.phases] == ['goal', 'keyframe', 'retry']
    assert (result.status, result.keyframe_jumps, result.final_phase) == ('failed', 1, [1000, 1001, 1002, 1003])


def test_a_resume_restores_phase_count_keyframe_jumps_and_used_sets():
    """Resume after phase 2 (P_2 = [15 .. 12]) with sets 0 and 2 of FAR used: 2 jumps restored; P_2 covers the
    one left, Q_1: phase 3 is Q_1 (3 jumps, none left), phase 4 the walks 11 .. 8, and max_phases = 4 counts the
    two phases before the resume. Kills run_curriculum mutants 47, 49 (restored jumps 1 / 2 per set), 171, 185
    (the checkpoints' used sets, phases_done), 232 (max_phases counted from the resume)."""
    point = ResumePoint(2, [15, 14, 13, 12], 1.0, [1.0], [0, 2])
    result, starts, records, points = _loop(11, keyframes=FAR, resume=point, max_phases=4)
    q1, p4 = [10, 11, 12, 13], [11, 10, 9, 8]
    assert _starts(starts) == [(3, 'keyframe', 0, K, 3, 0, q1), (4, 'extension', 50, K, 3, 0, p4)]
    assert [p.index for p in records] == [3, 4]
    assert _points(points) == [(2, [15, 14, 13, 12], 1.0, [1.0], [0, 2], 0), (3, q1, 1.0, [1.0, 1.0], [0, 1, 2], 0),
                               (4, p4, 1.0, [1.0] * 3, [0, 1, 2], 0)]
    assert (result.status, result.message, result.keyframe_jumps, result.final_phase) == \
           ('failed', 'max_phases = 4 reached before P_task', 3, p4)
    # resumed with max_phases phases done already: nothing more is trained
    done = _loop(11, resume=ResumePoint(4, p4, 1.0, [1.0] * 3, []), max_phases=4)[0]
    assert (done.status, done.phases, done.final_phase) == ('failed', [], p4)


class RandomWalkChain(CountdownChain):
    """Every random walk lands on a cell drawn from the curriculum's rng (never 0): the walks show the stream."""

    def random_walk(self, state, steps, rng):
        return 1 + int(rng.integers(10 ** 9))


def test_a_resumed_run_draws_from_the_stream_of_seed_and_phases_done():
    """run_curriculum(resume=point) draws from default_rng([seed, phases_done]), not default_rng(seed) (that
    would replay the fresh run's draws): its first extension is the one the administrator makes from P_i with
    that generator. Kills run_curriculum mutant 9 (the resume's stream replaced by the seed's)."""
    from trl_learning.phase_administrator import PhaseAdministrator
    cfg = TRLConfig(variant='plain', phase_size=K, max_walk_steps=X_MAX, seed=5, max_phases=4)
    current, n_i, earlier = [20, 21, 22, 23], 7.0, [6.0, 5.0]

    def first_extension(rng):
        return PhaseAdministrator(cfg).extend(current, n_i, earlier, RandomWalkChain(0), lambda s, m: 0.5,
                                              rng).states
    expected = first_extension(np.random.default_rng([5, 3]))
    assert expected != first_extension(np.random.default_rng(5))
    result = run_curriculum(RandomWalkChain(0), RecordingTrainer([]), cfg, record_states=True,
                            resume=ResumePoint(3, current, n_i, earlier, []))
    assert [p.states for p in result.phases] == [expected]


def test_keyframe_sets_replaced_during_a_run_keep_the_jump_count():
    """keyframe_updates (curriculum_node's ~/set_keyframes), asked before every extension: [999] (covered by P_1:
    jump to [1000 .. 1003]), nothing new, [9, 5] (P_3 = [15 .. 12] covers Q = [10 .. 13]: second jump, one set
    left), [] (off: P_5 = [11 .. 8] would cover Q(5) = [6 .. 9], but no jump). The new sets are drawn, like every
    walk, from the curriculum's one seeded generator. Kills run_curriculum mutants 250-273 (updates ignored, the
    count not carried, the new scheme or id list mis-built; 264: the new sets drawn without the generator)."""
    class RngSpyChain(WideChain):
        def __init__(self, countdown):
            super().__init__(countdown)
            self.rngs = []

        def sample_nearby(self, state, count, rng):
            self.rngs.append(rng)
            return super().sample_nearby(state, count, rng)

        def random_walk(self, state, steps, rng):
            self.rngs.append(rng)
            return super().random_walk(state, steps, rng)
    plan = iter([[999], None, [9, 5], []])
    env = RngSpyChain(15)
    result, starts, _, points = _loop(15, updates=lambda: next(plan, None), env=env)
    assert isinstance(env.rngs[0], np.random.Generator) and all(rng is env.rngs[0] for rng in env.rngs)
    assert len(env.rngs) == 1 + 3 + 4 * 4  # SampleNearby for P_1, for the 3 keyframe sets; 16 walks
    assert [p.source for p in result.phases] == ['goal', 'keyframe', 'extension', 'keyframe', 'extension',
                                                 'extension', 'extension']
    assert _starts(starts)[:4] == [(1, 'goal', 0, K, 0, 0, [1001, 1002, 1003, 1004]),
                                   (2, 'keyframe', 0, K, 1, 0, [1000, 1001, 1002, 1003]),
                                   (3, 'extension', 50, K, 1, 0, [15, 14, 13, 12]),
                                   (4, 'keyframe', 0, K, 2, 1, [10, 11, 12, 13])]
    assert [p.keyframes_used for p in points] == [[], [0], [0], [0], [], [], []]
    assert result.status == 'done' and result.final_phase == [3, 2, 1, 0]


def test_the_task_start_is_probed_only_after_an_easy_extension():
    """Every extension is 'full' (SuccessRate 0.5); P_task's would be 1.0, so a probe would end the run on it.
    Kills run_curriculum mutant 351 (`and` -> `or`: probed after every extension)."""
    asked = []

    def rate(trainer, state):
        asked.append(state)
        return 1.0 if state == 0 else 0.5
    result, *_ = _loop(100, rate_fn=rate, max_phases=4)
    assert [p.source for p in result.phases] == ['goal'] + ['extension'] * 3 and result.status == 'failed'
    assert 0 not in asked


def test_the_task_start_probe_measures_m_rollouts_of_each_task_start():
    """After an easy extension the loop asks SuccessRate(s, m) for s in P_task, m = success_rollouts, just
    before P_task trains. Kills run_curriculum mutants 360, 361 (None for the state or for m)."""
    from trl_learning.curriculum_api import PhaseTraining
    from trl_learning.toy_chain import ChainMDP
    log = []

    class EasyEverywhere:
        def train_phase(self, starts, hint_fn, threshold):
            log.append(('train', list(starts)))
            return PhaseTraining(iterations=len(starts), mastered=True, episodes=[])

        def success_rate(self, state, rollouts):
            log.append(('rate', state, rollouts))
            return 1.0
    cfg = TRLConfig(variant='plain', phase_size=4, max_walk_steps=4, max_phases=40, seed=0, success_rollouts=7)
    result = run_curriculum(ChainMDP(length=16, max_steps=80), EasyEverywhere(), cfg)
    assert [p.source for p in result.phases] == ['goal', 'task']
    assert log[-2:] == [('rate', 0, 7), ('train', [0])]


def test_a_phase_record_reports_what_the_tendency_holds():
    """PhaseRecord.tendency_held is the classifier's held_observations after the phase (TendencyClassifier drops
    its data at update, so it reports 0; this spy keeps every observation: 3 more per phase, as RecordingTrainer
    gives one episode of 2 and one of 1). Kills run_curriculum mutant 152 (always 0); 155 (1 without a classifier)
    is killed by the keyframe-jump test above."""
    class HoldingTendency:
        held_observations = 0

        def add_episode(self, observations, success):
            self.held_observations += len(observations)

        def update(self):
            pass

        def hints(self, observations):
            return np.zeros(len(observations))
    result = _loop(15, variant='trl', tendency=HoldingTendency())[0]
    assert result.status == 'done' and [p.tendency_held for p in result.phases] == [3, 6, 9, 12, 15]
    assert result.keyframe_jumps == 0  # no keyframes: kills run_curriculum mutant 395 (1 in the 'done' result)
