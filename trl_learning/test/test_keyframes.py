"""Eq. 5 and Alg. 3: J for constructed sets on both sides of 0.3 K, and the jump that removes Q_j."""
import math

import numpy as np
import pytest

from trl_learning.keyframes import KeyframeScheme, coverage
from trl_learning.trl_config import TRLConfig

DIMS = 12  # far vectors differ by >= 1 in every dimension: k = e^-12, about 6e-6


class VectorEnv:
    """States are vectors; SampleNearby(s, K) returns K copies of s shifted by 0 .. K-1 in dimension 0."""

    def sample_nearby(self, state, count, rng):
        return [np.asarray(state, dtype=float) + np.eye(DIMS)[0] * i * 10 for i in range(count)]

    def state_vector(self, state):
        return np.asarray(state, dtype=float)


def _phase(q, covered, k):
    far = [np.full(DIMS, 100.0 + i) for i in range(k - covered)]
    return [q[i] for i in range(covered)] + far


def test_coverage_is_sum_of_max_kernel():
    p = np.array([[0.0, 0.0], [5.0, 5.0]])
    q = np.array([[0.0, 0.5], [5.0, 5.0]])
    assert coverage(p, q) == pytest.approx(math.exp(-0.25) + 1.0)


@pytest.mark.parametrize('covered,jumps', [(2, False), (3, True), (4, True)])
def test_jump_iff_j_exceeds_three_tenths_of_k(covered, jumps):
    k = 10  # 0.3 K = 3: three exact matches give J = 3 + 7 e^-12 > 3, two give J ~ 2
    cfg = TRLConfig(phase_size=k)
    scheme = KeyframeScheme([np.zeros(DIMS)], VectorEnv(), cfg, np.random.default_rng(0))
    q = scheme.remaining[0]
    value = scheme.coverages(_phase(q, covered, k))[0]
    assert value == pytest.approx(covered, abs=1e-4)
    nxt = scheme.jump(_phase(q, covered, k))
    assert (nxt is not None) == jumps
    if jumps:
        assert nxt is q and scheme.remaining == [] and scheme.jumps == 1


def test_the_first_covered_set_wins_and_is_removed():
    k = 4
    keys = [np.full(DIMS, 1000.0), np.zeros(DIMS), np.full(DIMS, -1000.0)]
    scheme = KeyframeScheme(keys, VectorEnv(), TRLConfig(phase_size=k), np.random.default_rng(0))
    second = scheme.remaining[1]
    assert scheme.jump(_phase(second, 2, k)) is second
    assert len(scheme.remaining) == 2 and scheme.jump(_phase(second, 2, k)) is None


def test_empty_or_malformed_keyframes_are_refused():
    env, cfg, rng = VectorEnv(), TRLConfig(), np.random.default_rng(0)
    with pytest.raises(ValueError, match='the set is empty'):
        KeyframeScheme([], env, cfg, rng)
    with pytest.raises(ValueError, match=r'keyframes\[1\]: holds NaN'):
        KeyframeScheme([np.zeros(DIMS), np.full(DIMS, np.nan)], env, cfg, rng)
    with pytest.raises(ValueError, match='different lengths'):
        KeyframeScheme([np.zeros(DIMS), np.zeros(3)], env, cfg, rng)
    with pytest.raises(ValueError, match='phase_size'):
        KeyframeScheme([np.zeros(DIMS)], env, TRLConfig(phase_size=0), rng)


# --- boundary (issue 17): J exactly at 0.3 K

def test_j_exactly_three_tenths_of_k_does_not_jump():
    # sigma = 0.01 makes a far pair's k = e^-1200 = 0.0 exactly and a match's k = 1: J = covered exactly.
    # K = 10: 0.3 K = 3.0; J = 3.0 must not jump (J > 0.3 K, strictly); catches `>` -> `>=` in jump()
    k = 10
    cfg = TRLConfig(phase_size=k, kernel_sigma=0.01)
    assert cfg.keyframe_coverage * k == 3.0
    for covered, jumps in ((3, False), (4, True)):
        scheme = KeyframeScheme([np.zeros(DIMS)], VectorEnv(), cfg, np.random.default_rng(0))
        q = scheme.remaining[0]
        assert scheme.coverages(_phase(q, covered, k)) == [float(covered)]
        assert (scheme.jump(_phase(q, covered, k)) is not None) == jumps


def test_the_coverage_limit_comes_from_the_config():
    # keyframe_coverage = 0.5, K = 10: 5 matches do not jump, 6 do (catches a hard-coded 0.3 or a K of its own)
    k = 10
    cfg = TRLConfig(phase_size=k, kernel_sigma=0.01, keyframe_coverage=0.5)
    for covered, jumps in ((5, False), (6, True)):
        scheme = KeyframeScheme([np.zeros(DIMS)], VectorEnv(), cfg, np.random.default_rng(0))
        q = scheme.remaining[0]
        assert (scheme.jump(_phase(q, covered, k)) is not None) == jumps


def test_coverage_uses_the_config_kernel_parameters():
    # a phase of states 0.5 off Q in one dimension: e^-0.25 each with sigma 1, delta 0; 1 each with delta 0.3
    k = 4
    near = [np.eye(DIMS)[1] * 0.5 + np.eye(DIMS)[0] * i * 10 for i in range(k)]
    plain = KeyframeScheme([np.zeros(DIMS)], VectorEnv(), TRLConfig(phase_size=k), np.random.default_rng(0))
    forgiving = KeyframeScheme([np.zeros(DIMS)], VectorEnv(), TRLConfig(phase_size=k, kernel_delta=0.3),
                               np.random.default_rng(0))
    assert plain.coverages(near)[0] == pytest.approx(k * math.exp(-0.25))
    assert forgiving.coverages(near)[0] == pytest.approx(k)
