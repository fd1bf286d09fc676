"""The phase administrator of Tendency RL (paper Sec. 4.2, Eq. 4, Alg. 2).

x_i = ceil(x_max / (1 + exp(N_i - mean(N_1 .. N_{i-1}))))                      (Eq. 4)
P_{i+1}: sample s_old from P_i, random-walk x_i steps to s_new, keep s_new iff
alpha < SuccessRate(s_new) < beta and s_new is not already in P_{i+1}, until |P_{i+1}| = K   (Alg. 2)

Choices where the paper is silent (documented in TRLConfig too):
- First phase (no earlier N to average): mean := N_i, so x_1 = ceil(x_max / 2), the sigmoid's midpoint.
- x_i >= 1: for N_i far above the mean, x_max / (1 + e^z) rounds up to 1, never to 0 (a walk of 0 steps would
  only re-sample P_i).
- "Already in P_{i+1}": equal state vectors (np.array_equal), exact for discrete tasks.
- Candidates that keep failing the filter: see TRLConfig.candidate_budget (bounded, walk length adapted,
  'partial' or 'failed' status).
"""
import dataclasses
import math
from typing import Callable, List, Optional, Sequence

import numpy as np

from trl_learning.curriculum_api import CurriculumEnv, State
from trl_learning.trl_config import TRLConfig


def step_size(x_max: int, n_i: float, earlier_n: Sequence[float], scaling: str = 'paper') -> int:
    """Eq. 4. `earlier_n` are N_1 .. N_{i-1} (empty for the first phase). `scaling` (TRLConfig.eq4_scaling):
    'paper' z = N_i - mean(N), exactly Eq. 4; 'relative' z = (N_i - mean(N)) / mean(N), the same sigmoid on the
    deviation in units of the mean (raw episode counts differ by tens or hundreds, where the paper's sigmoid is
    already 0 or 1, so x_i swings between 1 and x_max)."""
    if x_max < 1:
        raise ValueError(f'x_max must be >= 1, got {x_max}')
    if scaling not in ('paper', 'relative'):
        raise ValueError(f"Eq. 4 scaling {scaling!r}: 'paper' or 'relative'")
    n_bar = float(np.mean(earlier_n)) if len(earlier_n) else float(n_i)
    z = float(n_i) - n_bar
    if scaling == 'relative':
        z /= max(1.0, n_bar)
    sigmoid = 1.0 / (1.0 + math.exp(z)) if z < 700 else 0.0  # exp(710) overflows a float
    return max(1, math.ceil(x_max * sigmoid))


@dataclasses.dataclass
class ExtensionProgress:
    """An extension under way (Alg. 2's loop state): what the resume file keeps between candidates, so that a
    stop does not throw away the candidates measured (an extension of Mario's phase 1 is ~80 candidates of 10
    rollouts, ~25 minutes here)."""

    step_size: int            # x_i from Eq. 4, which this extension began with
    x: int                    # the walk length in use now (adapted)
    new_states: List[State] = dataclasses.field(default_factory=list)   # accepted: alpha < SuccessRate < beta
    easy_states: List[State] = dataclasses.field(default_factory=list)  # distinct too-easy candidates
    easy_rates: List[float] = dataclasses.field(default_factory=list)
    candidates: int = 0
    too_hard: int = 0
    too_easy: int = 0
    duplicates: int = 0
    run_hard: int = 0         # rejections since the last accepted state or adaptation
    run_easy: int = 0
    since_adapt: int = 0      # candidates judged since the last adaptation (TRLConfig.walk_adaptation 'share')

    def copy(self) -> 'ExtensionProgress':
        """A copy that the running extension does not change (what a resume point holds)."""
        return dataclasses.replace(self, new_states=list(self.new_states), easy_states=list(self.easy_states),
                                   easy_rates=list(self.easy_rates))


@dataclasses.dataclass
class Extension:
    states: List[State]
    step_size: int            # x_i from Eq. 4 (or the fixed step size)
    final_step_size: int      # the walk length in use when the extension ended (after adaptation)
    candidates: int           # SuccessRate measurements made (candidates + duplicates <= budget * K)
    too_hard: int             # rejected with SuccessRate <= alpha
    too_easy: int             # rejected with SuccessRate >= beta
    duplicates: int           # rejected as already in P_{i+1}
    # 'full' (K states), 'partial' (budget ran out, >= min fraction), 'easy' (TRLConfig.accept_easy_extension), 'failed'
    status: str
    message: str = ''


class PhaseAdministrator:
    def __init__(self, config: TRLConfig):
        self.config = config.validate()

    def step_size_for(self, n_i: float, earlier_n: Sequence[float]) -> int:
        if self.config.step_size_mode == 'fixed':
            return self.config.fixed_step_size
        return step_size(self.config.max_walk_steps, n_i, earlier_n, self.config.eq4_scaling)

    def extend(self, phase: Sequence[State], n_i: float, earlier_n: Sequence[float], env: CurriculumEnv,
               success_rate: Callable[[State, int], float], rng: np.random.Generator,
               progress: Optional['ExtensionProgress'] = None,
               on_candidate: Optional[Callable[['ExtensionProgress'], None]] = None,
               previous_walk: int = 0,
               success_rates: Optional[Callable[[List[State], int], List[float]]] = None) -> Extension:
        """Alg. 2 with the bounded retry policy of TRLConfig.candidate_budget. `success_rate(s, m)`: SuccessRate
        of one candidate; `success_rates(states, m)`, where the trainer has one: of several, measured side by side
        (TRLConfig.candidate_batch; None: one success_rate after another). `progress`: an extension of this phase
        begun before a stop (ExtensionProgress, from the resume file), continued where it was;
        `on_candidate(progress)` after every measured candidate (what the resume file saves); `previous_walk`:
        the walk length the previous extension ended with (TRLConfig.extension_walk 'carry' begins there when it
        is longer than x_i; 0: none)."""
        cfg = self.config
        if not len(phase):
            raise ValueError('phase administrator: the current phase is empty')
        if success_rates is None:
            def success_rates(states, m, decided=None):  # one at a time, m rollouts each: nothing to stop early
                return [success_rate(s, m) for s in states]
        k = cfg.phase_size
        x_i = self.step_size_for(n_i, earlier_n)
        longest = max(x_i, cfg.easy_walk_limit * cfg.max_walk_steps)
        first = min(longest, max(x_i, previous_walk)) if cfg.extension_walk == 'carry' else x_i
        p = progress.copy() if progress is not None else ExtensionProgress(x_i, first)  # the caller's stays as is
        new_vectors = [np.asarray(env.state_vector(v), dtype=np.float64) for v in p.new_states]
        easy_vectors = [np.asarray(env.state_vector(v), dtype=np.float64) for v in p.easy_states]
        stop = False  # K too easy in a row at the longest walk: none will find a harder start (see below)
        while not stop and len(p.new_states) < k and p.candidates + p.duplicates < cfg.candidate_budget * k:
            batch = []  # (state, vector): up to candidate_batch walks, measured side by side
            while (len(batch) < cfg.candidate_batch
                   and p.candidates + len(batch) + p.duplicates < cfg.candidate_budget * k):
                s_new = env.random_walk(phase[int(rng.integers(len(phase)))], p.x, rng)
                vec = np.asarray(env.state_vector(s_new), dtype=np.float64)
                if any(np.array_equal(vec, v) for v in new_vectors + [b for _, b in batch]):
                    p.duplicates += 1  # no rollouts spent, but it uses up budget: a walk that only ever finds
                    continue           # accepted states must not loop forever
                batch.append((s_new, vec))
            if not batch:
                break
            states = [b for b, _ in batch]
            rates = (success_rates(states, cfg.success_rollouts, self.settled) if cfg.candidate_stop == 'decided'
                     else success_rates(states, cfg.success_rollouts))
            for (s_new, vec), rate in zip(batch, rates):
                if stop or len(p.new_states) >= k:
                    break  # measured side by side, but the extension was already decided
                p.candidates += 1
                stop = self.judge(p, s_new, vec, rate, new_vectors, easy_vectors, longest)
                if on_candidate is not None:
                    on_candidate(p)
        x, new_states = p.x, list(p.new_states)
        summary = (f'{len(new_states)}/{k} states from {p.candidates} candidates (x_i = {x_i}, ended at {x}; '
                   f'{p.too_hard} too hard, {p.too_easy} too easy, {p.duplicates} duplicates)')
        least = max(1, math.ceil(cfg.min_phase_fraction * k))
        if len(new_states) == k:
            status = 'full'
        elif len(new_states) >= least:
            status = 'partial'
        elif (cfg.accept_easy_extension and p.run_hard == 0 and x == longest
              and len(p.easy_states) >= least):
            status, new_states = 'easy', self.easy_frontier(phase, p.easy_states, easy_vectors, p.easy_rates, env)
            summary += f'; all too easy at x = {x}: {len(new_states)} of them form the next phase'
        else:
            status = 'failed'
        return Extension(new_states, x_i, x, p.candidates, p.too_hard, p.too_easy, p.duplicates, status, summary)

    def verdict(self, rate: float) -> str:
        """Alg. 2's filter on one SuccessRate: 'too_hard' (<= alpha), 'too_easy' (>= beta) or 'accepted'."""
        cfg = self.config
        return 'too_hard' if rate <= cfg.success_lower else 'too_easy' if rate >= cfg.success_upper else 'accepted'

    def settled(self, successes: int, outcomes: int) -> bool:
        """True when the m rollouts' verdict is known after `outcomes` of them (TRLConfig.candidate_stop): the
        fewest and the most successes the rest can bring get the same verdict."""
        m = self.config.success_rollouts
        left = max(0, m - outcomes)
        return self.verdict(successes / m) == self.verdict((successes + left) / m)

    def judge(self, p: 'ExtensionProgress', s_new: State, vec: np.ndarray, rate: float,
              new_vectors: List[np.ndarray], easy_vectors: List[np.ndarray], longest: int) -> bool:
        """Alg. 2's filter on one measured candidate, and the walk length's adaptation (TRLConfig.candidate_budget,
        walk_adaptation). True: K too easy in a row at the longest walk, so the extension stops
        (TRLConfig.accept_easy_extension)."""
        cfg, k = self.config, self.config.phase_size
        verdict = self.verdict(rate)
        accepted = verdict == 'accepted'
        if accepted:
            p.new_states.append(s_new)
            new_vectors.append(vec)
        elif verdict == 'too_hard':
            p.too_hard, p.run_hard = p.too_hard + 1, p.run_hard + 1
        else:
            p.too_easy, p.run_easy = p.too_easy + 1, p.run_easy + 1
            if not any(np.array_equal(vec, v) for v in easy_vectors):
                p.easy_states.append(s_new)
                p.easy_rates.append(rate)
                easy_vectors.append(vec)
        if cfg.walk_adaptation == 'run':  # K rejections in a row; an accepted state begins the count again
            if accepted:
                p.run_hard = p.run_easy = 0
                return False
            if p.run_hard + p.run_easy < k:
                return False
        else:  # 'share': every K candidates judged, by the share of them too easy or too hard
            p.since_adapt += 1
            if p.since_adapt < k:
                return False
        if (cfg.accept_easy_extension and p.run_easy == k and p.x == longest
                and len(p.easy_states) >= math.ceil(cfg.min_phase_fraction * k)):
            return True
        # too easy: walk farther, past x_max up to easy_walk_limit x x_max (see TRLConfig.easy_walk_limit)
        if cfg.walk_adaptation == 'run':
            p.x = max(1, p.x // 2) if p.run_hard >= p.run_easy else min(longest, 2 * p.x)
        elif 2 * p.run_easy > k:
            p.x = min(longest, 2 * p.x)
        elif 2 * p.run_hard > k:
            p.x = max(1, p.x // 2)
        p.run_hard = p.run_easy = p.since_adapt = 0
        return False

    def easy_frontier(self, phase: Sequence[State], easy_states: List[State], easy_vectors: List[np.ndarray],
                      easy_rates: List[float], env: CurriculumEnv) -> List[State]:
        """The next phase when every candidate was too easy (TRLConfig.easy_frontier): K of the too-easy
        candidates. 'hardest' (the default): the lowest measured SuccessRate first, ties broken by the distance
        from P_i (farthest first); 'phase': farthest from P_i; 'goal': farthest from the goal s^g.

        Why: without the (alpha, beta) filter nothing in Alg. 2 gives the walks a direction, and TRL keeps no
        earlier phases that could say where it has been. Farthest from P_i picks the walks' strays in any
        direction, back towards the goal too (in an open room the frontier wandered back and forth). Farthest
        from the goal in state space moved it outward in the room, but in a maze it led into dead ends far from
        the goal as the crow flies and stayed there (maze11: the same ten cells for six phases; see
        docs/results.md). The SuccessRate the filter measured is the one signal of difficulty the loop has:
        the least sure of the too-easy starts are the ones nearest the frontier of what the policy can do."""
        k = self.config.phase_size
        if self.config.easy_frontier == 'goal':
            ref = np.asarray(env.state_vector(env.goal_state()), dtype=np.float64)[None]
        else:
            ref = np.stack([np.asarray(env.state_vector(s), dtype=np.float64) for s in phase])
        distance = [float(np.linalg.norm(ref - v, axis=1).min()) for v in easy_vectors]
        if self.config.easy_frontier == 'hardest':
            order = sorted(range(len(easy_states)), key=lambda j: (easy_rates[j], -distance[j], -j))
        else:
            order = sorted(range(len(easy_states)), key=lambda j: (-distance[j], -j))
        return [easy_states[j] for j in order[:k]]
