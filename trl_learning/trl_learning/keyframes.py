"""The optional keyframe scheme of Tendency RL (paper Sec. 4.3, Eq. 5, Alg. 3).

Q_j = SampleNearby(s_kj, K) for every key state s_kj;
J(P) = sum_{s in P} max_{t in Q_j} k(s, t)                                     (Eq. 5)
When J(P_current) > 0.3 K, P_current covers states around s_kj: the next phase is Q_j (not an extension of
P_current), and Q_j is removed from the remaining keyframe sets. Sets are checked in the order given; the first
covered one wins (the paper's `break`).
"""
from typing import List, Optional, Sequence

import numpy as np

from trl_learning.curriculum_api import CurriculumEnv, State
from trl_learning.kernel import kernel_matrix
from trl_learning.trl_config import TRLConfig


def coverage(phase_vectors: np.ndarray, nearby_vectors: np.ndarray, sigma: float = 1.0,
             delta: float = 0.0) -> float:
    """Eq. 5: J = sum over s in P of max over t in Q of k(s, t)."""
    return float(kernel_matrix(phase_vectors, nearby_vectors, sigma, delta).max(axis=1).sum())


class KeyframeScheme:
    def __init__(self, keyframes: Sequence[State], env: CurriculumEnv, config: TRLConfig,
                 rng: np.random.Generator):
        self.config = config.validate()
        if keyframes is None or len(keyframes) == 0:
            raise ValueError('keyframes: the set is empty; give at least one key state, or no keyframe scheme')
        self.env = env
        vectors = []
        for j, key in enumerate(keyframes):
            try:
                vec = np.asarray(env.state_vector(key), dtype=np.float64)
            except Exception as exc:
                raise ValueError(f'keyframes[{j}]: not a state of this task ({exc})') from exc
            if not np.isfinite(vec).all():
                raise ValueError(f'keyframes[{j}]: holds NaN or inf')
            vectors.append(vec)
        sizes = sorted({v.size for v in vectors})
        if len(sizes) != 1:
            raise ValueError(f'keyframes: state vectors of different lengths {sizes}')
        self.remaining: List[List[State]] = []
        self._vectors: List[np.ndarray] = []
        for key in keyframes:  # Q_j = SampleNearby(s_kj, K)
            nearby = env.sample_nearby(key, config.phase_size, rng)
            self.remaining.append(list(nearby))
            self._vectors.append(np.stack([env.state_vector(s) for s in nearby]).astype(np.float64))
        self.jumps = 0
        self.last_jump_index = -1  # position in `remaining` of the set the last jump() took

    def coverages(self, phase: Sequence[State]) -> List[float]:
        p = np.stack([self.env.state_vector(s) for s in phase]).astype(np.float64)
        return [coverage(p, q, self.config.kernel_sigma, self.config.kernel_delta) for q in self._vectors]

    def mark_used(self, j: int) -> None:
        """Take the remaining set at position j out and count it as a jump: a resumed run's sets that the run it
        continues jumped to (trl_loop). last_jump_index is left as it is."""
        self.remaining.pop(j)
        self._vectors.pop(j)
        self.jumps += 1

    def jump(self, phase: Sequence[State]) -> Optional[List[State]]:
        """The next phase Q_j if the current phase covers a remaining keyframe set, else None."""
        if not self.remaining or not len(phase):
            return None
        limit = self.config.keyframe_coverage * self.config.phase_size
        for j, value in enumerate(self.coverages(phase)):
            if value > limit:
                self._vectors.pop(j)
                self.jumps += 1
                self.last_jump_index = j
                return self.remaining.pop(j)
        return None
