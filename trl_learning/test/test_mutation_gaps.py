"""Tests that kill mutants which survived scripts/mutation_test.sh (mutmut) on the TRL core: each one states a
property the other tests left open. The mutant each test was checked against is named in its docstring."""
import numpy as np
import pytest
import torch

from test_a3c_glue import CASES, LOGITS, VALUES, TableNet, _one_rollout, config, ids_of, make_worker, obs
from trl_common.task_types import Step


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
    from trl_learning.a3c import EpisodeHook

    class Keep(EpisodeHook):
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
