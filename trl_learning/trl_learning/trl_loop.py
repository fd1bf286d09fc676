"""The Tendency RL loop (paper Alg. 1, with the keyframes of Alg. 3), and its baselines on the same code path.

    P_1 <- SampleNearby(s^g, K); train from P_1 with the environment's reward; train T
    while P_i does not meet P^task:
        P_{i+1} <- Q_j if P_i covers keyframe set Q_j (Alg. 3) else PhaseAdministrator(P_i, N_i)   (Alg. 2)
        train from P_{i+1} with the hybrid reward; update T (then drop the phase's data); i <- i + 1

Variants (TRLConfig.variant): 'trl' as above; 'rcg' (Florensa et al. 2017) trains each phase on its new starts
plus old starts replayed from every earlier phase, with no tendency reward, and so keeps a growing history;
'plain' keeps neither. TRLConfig.step_size_mode = 'fixed' replaces Eq. 4 by a constant x (Fig. 4's ablation).

"P_i meets P^task": some s in P_i and t in P^task with k(s, t) > task_match_threshold (Eq. 1; equal discrete
states give k = 1).

An extension that fails (TRLConfig.candidate_budget) trains on P_i again and retries; the retraining's
iterations add to N_i, so Eq. 4 then picks a shorter walk. After max_failed_extensions failures in a row, or
max_phases phases, the loop stops 'failed' with the last extension's numbers in its message.

Resuming (the node suite's `trl train --resume`): after every trained phase `on_checkpoint` gets a ResumePoint
(the current P_i, N_i, the earlier N's, which keyframe sets were used); `run_curriculum(resume=point)` continues
from there with the next extension, exactly as the loop would have. Only the last point is needed: TRL keeps no
history (RCG's replay history is not restored; resuming an 'rcg' run restarts its history).
"""
import dataclasses
from typing import Callable, List, Optional, Sequence

import numpy as np

from trl_learning.curriculum_api import CurriculumEnv, State, Tendency, Trainer
from trl_learning.kernel import kernel_matrix
from trl_learning.keyframes import KeyframeScheme
from trl_learning.phase_administrator import Extension, PhaseAdministrator
from trl_learning.trl_config import TRLConfig


@dataclasses.dataclass
class PhaseRecord:
    index: int
    source: str               # 'goal', 'extension', 'keyframe', 'retry', 'task' (see probe_task_start_when_easy)
    size: int
    step_size: int            # x used to make this phase (0 for goal / keyframe phases)
    iterations: int           # N_i
    mastered: bool
    training_starts: int      # start states trained from (RCG adds replayed old starts)
    history_size: int         # start states the curriculum keeps from earlier phases (0 for TRL and plain)
    tendency_held: int        # observations the tendency classifier still holds after the phase (0 for TRL)
    extension: Optional[Extension] = None
    # The phase's start states, only with run_curriculum(record_states=True) (plots, tests): kept for every
    # phase they would be a history of all start sets, which TRL must not keep.
    states: List[State] = dataclasses.field(default_factory=list, repr=False)


@dataclasses.dataclass
class PhaseStart:
    """Announced before a phase trains (the node suite publishes it as PhaseStatus)."""

    index: int
    source: str
    step_size: int
    size: int
    keyframe_jumps: int
    keyframes_left: int
    states: List[State] = dataclasses.field(default_factory=list, repr=False)  # the set itself, for logs/plots


@dataclasses.dataclass
class ResumePoint:
    phases_done: int          # phases trained so far; the next one is phases_done + 1
    current: List[State]      # P_i
    n_i: float                # N_i
    earlier_n: List[float]    # N_1 .. N_{i-1} (Eq. 4's mean)
    keyframes_used: List[int]  # indices (in the given keyframe order) of the sets already jumped to
    failures: int = 0         # failed extensions in a row


@dataclasses.dataclass
class CurriculumResult:
    status: str               # 'done' (met P^task) or 'failed'
    message: str
    phases: List[PhaseRecord]
    keyframe_jumps: int
    final_phase: List[State] = dataclasses.field(default_factory=list, repr=False)  # the last P_i


def meets(phase_vectors: np.ndarray, task_vectors: np.ndarray, config: TRLConfig) -> bool:
    k = kernel_matrix(phase_vectors, task_vectors, config.kernel_sigma, config.kernel_delta)
    return bool((k > config.task_match_threshold).any())


def _vectors(env: CurriculumEnv, states: Sequence[State]) -> np.ndarray:
    return np.stack([np.asarray(env.state_vector(s), dtype=np.float64) for s in states])


def run_curriculum(env: CurriculumEnv, trainer: Trainer, config: TRLConfig, tendency: Optional[Tendency] = None,
                   keyframes: Optional[Sequence[State]] = None,
                   on_phase: Optional[Callable[[PhaseRecord], None]] = None,
                   record_states: bool = False,
                   on_phase_start: Optional[Callable[[PhaseStart], None]] = None,
                   on_checkpoint: Optional[Callable[[ResumePoint], None]] = None,
                   resume: Optional[ResumePoint] = None,
                   keyframe_updates: Optional[Callable[[], Optional[Sequence[State]]]] = None) -> CurriculumResult:
    config.validate()
    if config.uses_tendency and tendency is None:
        raise ValueError("variant 'trl' needs a tendency classifier")
    # a resumed run draws from a different stream than the run it continues (same seed would replay phase 1's)
    rng = np.random.default_rng([config.seed, resume.phases_done] if resume else config.seed)
    administrator = PhaseAdministrator(config)
    scheme = KeyframeScheme(keyframes, env, config, rng) if keyframes is not None else None
    off_jumps = 0  # jumps made while keyframes were on, when ~/set_keyframes has turned them off since

    def jumps_now() -> int:
        return scheme.jumps if scheme else off_jumps
    keyframe_ids = list(range(len(keyframes))) if keyframes is not None else []  # ids of scheme.remaining
    if resume is not None and scheme is not None:
        for j in sorted(resume.keyframes_used, reverse=True):
            if j not in keyframe_ids:
                raise ValueError(f'resume: keyframe set {j} does not exist ({len(keyframe_ids)} sets)')
            pos = keyframe_ids.index(j)
            scheme.remaining.pop(pos)
            scheme._vectors.pop(pos)
            keyframe_ids.pop(pos)
            scheme.jumps += 1
    task_vectors = _vectors(env, env.task_start_states())
    history: List[State] = []   # RCG's replay of every earlier start state; stays empty for TRL and plain
    earlier_n: List[float] = []
    phases: List[PhaseRecord] = []

    def train(states, source, x, extension=None) -> PhaseRecord:
        starts = list(states)
        # RCG's replay: about rcg_replay_fraction of the training starts, at least one; none for a fraction of 0
        if config.keeps_history and history and config.rcg_replay_fraction > 0:
            n_old = int(round(config.rcg_replay_fraction / (1 - config.rcg_replay_fraction) * len(starts)))
            picks = rng.integers(len(history), size=max(1, n_old))
            starts += [history[int(p)] for p in picks]
        # Phase 1 trains with the environment's reward alone (Alg. 1): the classifier has seen nothing yet.
        index = len(phases) + 1 + offset
        hint_fn = tendency.hints if (config.uses_tendency and index > 1) else None
        if on_phase_start:
            on_phase_start(PhaseStart(index, source, x, len(states), jumps_now(),
                                      len(scheme.remaining) if scheme else 0, list(states)))
        result = trainer.train_phase(starts, hint_fn, config.mastery_threshold)
        if config.uses_tendency:
            for episode in result.episodes:
                tendency.add_episode(episode.observations, episode.success)
            if result.episodes or result.episodes_held_remotely:
                tendency.update()  # and the phase's data is dropped inside
        if config.keeps_history:
            history.extend(states)
        record = PhaseRecord(index=index, source=source, size=len(states), step_size=x,
                             iterations=result.iterations, mastered=result.mastered,
                             training_starts=len(starts), history_size=len(history),
                             tendency_held=tendency.held_observations if tendency is not None else 0,
                             extension=extension if record_states or extension is None
                             else dataclasses.replace(extension, states=[]),
                             states=list(states) if record_states else [])
        phases.append(record)
        if on_phase:
            on_phase(record)
        return record

    def checkpoint():
        if on_checkpoint:
            used = [j for j in range(len(keyframes or [])) if j not in keyframe_ids]
            on_checkpoint(ResumePoint(len(phases) + offset, list(current), n_i, list(earlier_n), used, failures))

    if resume is None:
        offset = 0
        current = env.sample_nearby(env.goal_state(), config.phase_size, rng)
        record = train(current, 'goal', 0)
        n_i = float(record.iterations)
        failures = 0
    else:
        if not resume.current:
            raise ValueError('resume: the saved phase holds no start states')
        offset, current, n_i = resume.phases_done, list(resume.current), float(resume.n_i)
        earlier_n, failures = list(resume.earlier_n), resume.failures
    checkpoint()
    while not meets(_vectors(env, current), task_vectors, config):
        if len(phases) + offset >= config.max_phases:
            return CurriculumResult('failed', f'max_phases = {config.max_phases} reached before P_task',
                                    phases, jumps_now(), list(current))
        new_keyframes = keyframe_updates() if keyframe_updates else None
        if new_keyframes is not None:  # replaced from outside (curriculum_node's ~/set_keyframes); [] = off
            jumps = jumps_now()  # the count goes on across replaced (or switched-off) keyframe sets
            scheme = KeyframeScheme(new_keyframes, env, config, rng) if len(new_keyframes) else None
            if scheme:
                scheme.jumps = jumps
            else:
                off_jumps = jumps
            keyframes, keyframe_ids = list(new_keyframes), list(range(len(new_keyframes)))
        jump = scheme.jump(current) if scheme else None
        if jump is not None:
            earlier_n.append(n_i)
            current = jump
            keyframe_ids.pop(scheme.last_jump_index)
            record = train(current, 'keyframe', 0)
            n_i = float(record.iterations)
            checkpoint()
            continue
        ext = administrator.extend(current, n_i, earlier_n, env, trainer.success_rate, rng)
        if ext.status == 'failed':
            failures += 1
            if failures >= config.max_failed_extensions:
                return CurriculumResult('failed', f'{failures} extensions in a row failed the alpha/beta filter; '
                                        f'last: {ext.message}', phases, jumps_now(),
                                        list(current))
            record = train(current, 'retry', ext.step_size, ext)  # same phase again; N_i grows
            n_i += record.iterations
            checkpoint()
            continue
        failures = 0
        earlier_n.append(n_i)
        source = 'extension'
        if ext.status == 'easy' and config.probe_task_start_when_easy:
            starts = list(env.task_start_states())
            rate = float(np.mean([trainer.success_rate(s, config.success_rollouts) for s in starts]))
            if rate >= config.success_upper:  # the task start is mastered already: train on P_task and end
                current, source = starts, 'task'
            else:
                current = ext.states
        else:
            current = ext.states
        record = train(current, source, ext.step_size, ext)
        n_i = float(record.iterations)
        checkpoint()
    return CurriculumResult('done', f'P_{len(phases) + offset} meets P_task', phases, jumps_now(),
                            list(current))
