"""Eq. 1 and Eq. 2 against hand-computed values."""
import math

import numpy as np
import pytest

from trl_learning.kernel import RevisitDetector, kernel, kernel_matrix, normalise
from trl_learning.trl_config import TRLConfig


def test_identical_vectors_give_one():
    assert kernel([0.3, 0.7], [0.3, 0.7]) == 1.0


def test_hand_computed_value():
    # (0 - 0.5)^2 + (0 - 0.2)^2 = 0.25 + 0.04 = 0.29
    assert kernel([0, 0], [0.5, 0.2]) == pytest.approx(math.exp(-0.29))


def test_sigma_divides_the_sum():
    assert kernel([0, 0], [0.5, 0.2], sigma=2.0) == pytest.approx(math.exp(-0.145))


def test_delta_forgives_small_differences_per_dimension():
    # max(0.25 - 0.1, 0) + max(0.04 - 0.1, 0) = 0.15 + 0
    assert kernel([0, 0], [0.5, 0.2], delta=0.1) == pytest.approx(math.exp(-0.15))


def test_each_dimension_is_clipped_at_one():
    assert kernel([0], [3.0]) == pytest.approx(math.exp(-1))          # 9 -> 1
    assert kernel([0, 0], [3.0, 10.0]) == pytest.approx(math.exp(-2))  # 9, 100 -> 1, 1
    assert kernel([0, 0], [3.0, 0.5]) == pytest.approx(math.exp(-1.25))


def test_matrix_matches_pairwise_values():
    xs, ys = np.array([[0, 0], [1, 1]]), np.array([[0.5, 0.2], [0, 0], [3, 0]])
    m = kernel_matrix(xs, ys, sigma=1.5, delta=0.05)
    for a in range(2):
        for b in range(3):
            assert m[a, b] == pytest.approx(kernel(xs[a], ys[b], sigma=1.5, delta=0.05))


def test_shape_mismatch_is_an_error():
    with pytest.raises(ValueError, match='different shapes'):
        kernel([0, 0], [0, 0, 0])


def test_uint8_images_are_scaled_to_unit_range():
    img = np.array([[0, 255], [51, 102]], dtype=np.uint8)
    assert normalise(img).tolist() == [0.0, 1.0, 0.2, 0.4]
    assert normalise(np.array([2.5, -1.0])).tolist() == [2.5, -1.0]  # floats as they are


def test_rho_is_the_max_over_the_window():
    det = RevisitDetector(window=3)
    det.observe(np.array([0.0]))
    det.observe(np.array([0.5]))
    # k([0.1],[0]) = exp(-0.01), k([0.1],[0.5]) = exp(-0.16)
    assert det.rho(np.array([0.1])) == pytest.approx(math.exp(-0.01))


def test_a_state_seen_within_d_frames_is_a_revisit():
    a, b = np.array([0.0, 0.0]), np.array([1.0, 1.0])  # k(a, b) = exp(-2) < 0.9
    det = RevisitDetector(window=2, threshold=0.9)
    assert [det.observe(x) for x in (a, b, a)] == [False, False, True]


def test_a_state_older_than_d_frames_is_not_a_revisit():
    a, b = np.array([0.0, 0.0]), np.array([1.0, 1.0])
    det = RevisitDetector(window=1, threshold=0.9)
    assert [det.observe(x) for x in (a, b, a)] == [False, False, False]


def test_reset_forgets_the_episode():
    det = RevisitDetector(window=5)
    det.observe(np.zeros(2))
    det.reset()
    assert det.observe(np.zeros(2)) is False


def test_threshold_is_strict():
    # rho = exp(-0.01) ~ 0.990: a revisit for threshold 0.9, not for 0.995
    for threshold, expected in ((0.9, True), (0.995, False)):
        det = RevisitDetector(window=2, threshold=threshold)
        det.observe(np.array([0.0]))
        assert det.observe(np.array([0.1])) is expected


def test_window_is_twenty_percent_of_max_steps():
    assert TRLConfig().revisit_window(100) == 20
    assert TRLConfig().revisit_window(3) == 1
    with pytest.raises(ValueError, match='max_episode_steps'):
        TRLConfig().revisit_window(0)


def test_observation_of_another_size_is_an_error():
    det = RevisitDetector(window=2)
    det.observe(np.zeros(4))
    with pytest.raises(ValueError, match='3 values'):
        det.observe(np.zeros(3))


# --- boundaries (issue 17): rho exactly at the threshold, delta above a difference

AT_09 = 0.3245928459745012  # kernel([0], [AT_09]) is exactly 0.9 in float64 (checked below)


def test_rho_exactly_at_the_threshold_is_not_a_revisit():
    # revisit iff rho > 0.9, strictly (paper: "if rho is larger than 0.9"); catches `>` -> `>=` in observe()
    assert kernel([0.0], [AT_09]) == 0.9 and kernel_matrix([[0.0]], [[AT_09]])[0, 0] == 0.9
    det = RevisitDetector(window=2, threshold=0.9)
    det.observe(np.array([0.0]))
    assert det.rho(np.array([AT_09])) == 0.9
    assert det.observe(np.array([AT_09])) is False
    just_inside = AT_09 - 1e-9  # k ~ 0.9 + 6e-10
    det = RevisitDetector(window=2, threshold=0.9)
    det.observe(np.array([0.0]))
    assert kernel([0.0], [just_inside]) > 0.9 and det.observe(np.array([just_inside])) is True


def test_the_hybrid_reward_uses_the_strict_threshold_of_the_config():
    from trl_learning.hybrid_reward import HybridReward
    shaper = HybridReward(TRLConfig(variant='plain'), max_episode_steps=10)  # d = 2, threshold 0.9
    shaper.start_episode(np.array([0.0]))
    terms = shaper.shape(np.array([[AT_09], [0.0]]), [0.0, 0.0])
    assert terms.revisited.tolist() == [False, True]  # at 0.9: no revisit; the start again: k = 1, a revisit


def test_delta_larger_than_the_squared_difference_gives_one():
    # Eq. 1 subtracts delta from the *squared* difference per dimension, floored at 0: with delta = 0.3 the
    # differences 0.5 (0.25) and 0.2 (0.04) both count as 0. An |x - y| - delta rule would give 0.2 -> e^-0.04;
    # a missing floor e^+0.31 > 1.
    assert kernel([0, 0], [0.5, 0.2], delta=0.3) == 1.0
    assert kernel([0, 0], [0.5, 0.2], delta=0.26) == 1.0
    assert kernel([0, 0], [0.5, 0.2], delta=0.24) == pytest.approx(math.exp(-0.01))
    assert kernel_matrix([[0, 0]], [[0.5, 0.2]], delta=0.3)[0, 0] == 1.0


def test_the_detector_and_the_hybrid_reward_pass_delta_on():
    # k([0], [0.5]) = e^-0.25 ~ 0.78: no revisit without delta, k = 1 (a revisit) with delta = 0.3
    for delta, expected in ((0.0, False), (0.3, True)):
        det = RevisitDetector(window=2, delta=delta)
        det.observe(np.array([0.0]))
        assert det.observe(np.array([0.5])) is expected
    from trl_learning.hybrid_reward import HybridReward
    shaper = HybridReward(TRLConfig(variant='plain', kernel_delta=0.3), max_episode_steps=10)
    shaper.start_episode(np.array([0.0]))
    assert shaper.shape(np.array([[0.5]]), [0.0]).revisited.tolist() == [True]


def test_the_detector_passes_sigma_on():
    # k([0], [0.5]) = e^-0.25 ~ 0.78 < 0.9; with sigma = 4, e^-0.0625 ~ 0.94 > 0.9
    det = RevisitDetector(window=2, sigma=4.0)
    det.observe(np.array([0.0]))
    assert det.observe(np.array([0.5])) is True


def _rho_as_written(frames, vec, window, sigma, delta):
    """Eq. 2 straight from its definition: max over the d most recent frames of Eq. 1."""
    recent = frames[-window:]
    return max((kernel(vec, f, sigma, delta) for f in recent), default=0.0)


@pytest.mark.parametrize('scale,delta,sigma', [(1.0, 0.0, 1.0),   # the fast path: values in [0, 1]
                                               (1.0, 0.0, 3.0),
                                               (3.0, 0.0, 1.0),   # width 3: the clip bites, kernel_matrix
                                               (1.0, 0.05, 1.0)])  # delta > 0: kernel_matrix
def test_the_detectors_rho_is_eq_2_as_written_over_a_wrapping_window(scale, delta, sigma):
    """The ring buffer and the squared-distance path give Eq. 2's rho (to rounding), the window wrapping around
    several times; revisits (a frame seen 2 steps ago) and far frames both occur."""
    rng = np.random.default_rng(3)
    base = rng.random((6, 12)) * scale
    detector = RevisitDetector(window=4, sigma=sigma, delta=delta, threshold=0.9)
    seen, revisits = [], 0
    for t in range(40):
        vec = base[t % 2] if t % 5 else rng.random(12) * scale
        expected = _rho_as_written(seen, vec, 4, sigma, delta)
        assert detector.rho(vec) == pytest.approx(expected, rel=1e-9, abs=1e-12)
        assert detector.observe(vec) == (expected > 0.9)
        revisits += expected > 0.9
        seen.append(vec)
    assert 10 < revisits < 40
    detector.reset()
    assert detector.rho(base[0]) == 0.0
