"""n-step returns and GAE against closed-form values (in the style of SB3's test_gae.py)."""
import numpy as np
import pytest

from trl_learning.returns import gae, n_step_returns

R = [1.0, 1.0, 1.0]
V = [0.0, 0.0, 0.0]


def test_terminated_end_does_not_bootstrap():
    out = n_step_returns(R, V, [9, 9, 9], [False, False, True], [False] * 3, gamma=0.5)
    assert out.tolist() == [1.75, 1.5, 1.0]      # 1 + .5 + .25, 1 + .5, 1


def test_truncated_end_bootstraps_from_the_final_observation():
    out = n_step_returns(R, V, [0, 0, 2.0], [False] * 3, [False, False, True], gamma=0.5)
    assert out.tolist() == [2.0, 2.0, 2.0]       # R2 = 1 + .5 * 2; R1 = 1 + .5 * 2; R0 = 1 + .5 * 2


def test_rollout_cut_by_t_max_bootstraps_from_the_last_value():
    out = n_step_returns(R, V, [0, 0, 4.0], [False] * 3, [False] * 3, gamma=0.5)
    assert out.tolist() == [2.25, 2.5, 3.0]      # R2 = 1 + 2; R1 = 1 + 1.5; R0 = 1 + 1.25


def test_an_episode_boundary_inside_the_rollout():
    rewards, nv = [1.0, 2.0, 3.0], [5.0, 7.0, 10.0]
    out = n_step_returns(rewards, V, nv, [False, True, False], [False] * 3, gamma=1.0)
    assert out.tolist() == [3.0, 2.0, 13.0]
    out = n_step_returns(rewards, V, nv, [False, False, False], [False, True, False], gamma=1.0)
    assert out.tolist() == [10.0, 9.0, 13.0]     # truncated at t=1: R1 = 2 + V(s_2') = 9


def test_gae_with_lambda_one_equals_returns_minus_values():
    rng = np.random.default_rng(0)
    r, v, nv = rng.normal(size=6), rng.normal(size=6), rng.normal(size=6)
    nv[:-1] = v[1:]  # consistent values within the rollout
    term = np.array([0, 0, 1, 0, 0, 0], bool)
    trunc = np.array([0, 0, 0, 0, 1, 0], bool)
    nv[2], nv[4] = 123.0, 0.7  # after a terminal step nv is ignored; after truncation it is the final obs value
    adv = gae(r, v, nv, term, trunc, gamma=0.9, lam=1.0)
    ret = n_step_returns(r, v, nv, term, trunc, gamma=0.9)
    assert adv == pytest.approx(ret - v)


def test_gae_closed_form():
    r, v, nv = [1.0, 0.0], [0.5, 0.2], [0.2, 0.4]
    g, lam = 0.9, 0.5
    d1 = 0.0 + g * 0.4 - 0.2
    d0 = 1.0 + g * 0.2 - 0.5
    adv = gae(r, v, nv, [False, False], [False, False], gamma=g, lam=lam)
    assert adv == pytest.approx([d0 + g * lam * d1, d1])
    adv = gae(r, v, nv, [True, False], [False, False], gamma=g, lam=lam)
    assert adv[0] == pytest.approx(1.0 - 0.5)    # terminal: no bootstrap, no carry-over


def test_gae_truncated_inside_the_rollout_bootstraps_and_does_not_carry_over():
    r, v, nv = [1.0, 0.0], [0.5, 0.2], [0.3, 0.4]
    g, lam = 0.9, 0.5
    adv = gae(r, v, nv, [False, False], [True, False], gamma=g, lam=lam)
    assert adv == pytest.approx([1.0 + g * 0.3 - 0.5, 0.0 + g * 0.4 - 0.2])  # A_0 = delta_0 with V(s_1') = .3


def test_bad_input():
    with pytest.raises(ValueError, match='both terminated and truncated'):
        n_step_returns([1], [0], [0], [True], [True], 0.9)
    with pytest.raises(ValueError, match='one length'):
        gae([1, 2], [0], [0], [False], [False], 0.9, 0.9)
