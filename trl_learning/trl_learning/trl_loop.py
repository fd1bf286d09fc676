"""The Tendency RL loop (paper Alg. 1, with the keyframes of Alg. 3), and its baselines on the same code path.

    P_1 <- SampleNearby(s^g, K); train from P_1 with the environment's reward; train T
    while P_i does not meet P^task:
        P_{i+1} <- Q_j if P_i covers keyframe set Q_j (Alg. 3) else PhaseAdministrator(P_i, N_i)   (Alg. 2)
        train from P_{i+1} with the hybrid reward; update T (then drop the phase's data); i <- i + 1

(_CurriculumRun.run below is this loop, one method per step.)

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
history (RCG's replay history is not restored; resuming an 'rcg' run restarts its history). While an extension
runs, the point also carries its progress (ExtensionProgress: the candidates accepted, the too-easy ones, the
counts, the adapted walk length), saved every EXTENSION_SAVE_S, and a resume goes on with it: a stop costs the
candidates of the last seconds, not the extension (its random walks are new draws: the generator's state is not
saved).
"""
import dataclasses
import time
from typing import Callable, List, Optional, Sequence

import numpy as np

from trl_learning.curriculum_api import CurriculumEnv, State, Tendency, Trainer
from trl_learning.kernel import kernel_matrix
from trl_learning.keyframes import KeyframeScheme
from trl_learning.phase_administrator import Extension, ExtensionProgress, PhaseAdministrator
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


# How often an extension under way is saved into the resume point (curriculum.json): a few seconds of candidates
# at most are measured again after a stop, and a maze's fast extensions do not write the file per candidate.
EXTENSION_SAVE_S = 5.0


@dataclasses.dataclass
class ResumePoint:
    phases_done: int          # phases trained so far; the next one is phases_done + 1
    current: List[State]      # P_i
    n_i: float                # N_i
    earlier_n: List[float]    # N_1 .. N_{i-1} (Eq. 4's mean)
    keyframes_used: List[int]  # indices (in the given keyframe order) of the sets already jumped to
    failures: int = 0         # failed extensions in a row
    extension: Optional[ExtensionProgress] = None  # P_i's extension under way (saved every EXTENSION_SAVE_S)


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


class _CurriculumRun:
    """One run of the loop. Its state is P_i (`current`) and N_i (`n_i`), the earlier N's, the keyframe sets
    not yet jumped to, the failed extensions in a row, and RCG's history. Each method is one step of Alg. 1-3,
    and run() is the loop itself. Every rng draw comes from this run's `rng`, in the order the loop makes them:
    the keyframe sets' SampleNearby (again when they are replaced), P_1's, each phase's RCG replay picks and
    each extension's samples and walks."""

    def __init__(self, env: CurriculumEnv, trainer: Trainer, config: TRLConfig, tendency: Optional[Tendency],
                 keyframes: Optional[Sequence[State]], on_phase: Optional[Callable[[PhaseRecord], None]],
                 record_states: bool, on_phase_start: Optional[Callable[[PhaseStart], None]],
                 on_checkpoint: Optional[Callable[[ResumePoint], None]], resume: Optional[ResumePoint],
                 keyframe_updates: Optional[Callable[[], Optional[Sequence[State]]]]):
        config.validate()
        if config.uses_tendency and tendency is None:
            raise ValueError("variant 'trl' needs a tendency classifier")
        self.env, self.trainer, self.config, self.tendency = env, trainer, config, tendency
        self.on_phase, self.on_phase_start, self.on_checkpoint = on_phase, on_phase_start, on_checkpoint
        self.record_states, self.resume, self.keyframe_updates = record_states, resume, keyframe_updates
        # a resumed run draws from a different stream than the run it continues (same seed would replay phase 1's)
        self.rng = np.random.default_rng([config.seed, resume.phases_done] if resume else config.seed)
        self.administrator = PhaseAdministrator(config)
        self.scheme = KeyframeScheme(keyframes, env, config, self.rng) if keyframes is not None else None
        self.off_jumps = 0  # jumps made while keyframes were on, when ~/set_keyframes has turned them off since
        self.keyframes = keyframes
        self.keyframe_ids = list(range(len(keyframes))) if keyframes is not None else []  # ids of scheme.remaining
        if resume is not None and self.scheme is not None:
            self.drop_used_keyframes(resume.keyframes_used)
        self.task_vectors = _vectors(env, env.task_start_states())
        self.history: List[State] = []   # RCG's replay of every earlier start state; stays empty for TRL and plain
        # TRLConfig.previous_phase_replay: the last phase trained (not a retry), and the one replayed while P_i trains
        self.last_trained: List[State] = []
        self.replayed: List[State] = []
        self.earlier_n: List[float] = []
        self.phases: List[PhaseRecord] = []
        self.offset = 0                  # phases trained before a resume
        self.current: Sequence[State] = []
        self.n_i = 0.0
        self.failures = 0
        self.pending_extension: Optional[ExtensionProgress] = None  # a resumed run's extension under way
        self.last_walk = 0  # the walk length the last extension ended with (0: none since this start)

    def run(self) -> CurriculumResult:
        cfg = self.config
        if self.resume is None:  # Alg. 1: P_1 <- SampleNearby(s^g, K); train pi from P_1 with r^f; train T
            self.start_from_goal()
        else:                    # or go on from the last checkpoint, with the next extension
            self.restore(self.resume)
        self.checkpoint(self.pending_extension)
        while not self.meets_task():  # while P_i does not meet P^task (Eq. 1)
            if self.phases_done >= cfg.max_phases:
                return self.result('failed', f'max_phases = {cfg.max_phases} reached before P_task')
            self.take_keyframe_updates()  # Q_1 .. Q_n replaced from outside ([] = off)
            jump = self.keyframe_jump()   # Alg. 3: P_i covers a remaining Q_j (Eq. 5)?
            if jump is not None:
                self.next_phase(jump, 'keyframe', 0)  # P_{i+1} <- Q_j
                continue
            ext = self.extend()           # Alg. 2: P_{i+1} <- PhaseAdministrator(P_i, N_i), x_i by Eq. 4
            if ext.status == 'failed':    # too few walks passed alpha < SuccessRate < beta
                self.failures += 1
                if self.failures >= cfg.max_failed_extensions:
                    return self.result('failed', f'{self.failures} extensions in a row failed the alpha/beta '
                                       f'filter; last: {ext.message}')
                self.retry(ext)           # P_i again; N_i grows, so Eq. 4 then picks a shorter walk
                continue
            self.failures = 0
            self.next_phase(*self.extension_or_task(ext), ext.step_size, ext)  # P_{i+1} <- the extension
        return self.result('done', f'P_{self.phases_done} meets P_task')

    # --- the steps of run() -------------------------------------------------------------------------------------

    @property
    def phases_done(self) -> int:
        return len(self.phases) + self.offset

    @property
    def keyframe_jumps(self) -> int:
        return self.scheme.jumps if self.scheme else self.off_jumps

    def meets_task(self) -> bool:
        return meets(_vectors(self.env, self.current), self.task_vectors, self.config)

    def result(self, status: str, message: str) -> CurriculumResult:
        return CurriculumResult(status, message, self.phases, self.keyframe_jumps, list(self.current))

    def start_from_goal(self):
        """Alg. 1's first phase: P_1 <- SampleNearby(s^g, K), trained with the environment's reward alone."""
        self.current = self.env.sample_nearby(self.env.goal_state(), self.config.phase_size, self.rng)
        self.n_i = float(self.train_phase(self.current, 'goal', 0).iterations)

    def restore(self, resume: ResumePoint):
        if not resume.current:
            raise ValueError('resume: the saved phase holds no start states')
        self.offset, self.current, self.n_i = resume.phases_done, list(resume.current), float(resume.n_i)
        self.earlier_n, self.failures = list(resume.earlier_n), resume.failures
        self.pending_extension = resume.extension

    def drop_used_keyframes(self, used: Sequence[int]):
        """A resumed run's keyframe sets that its earlier run jumped to (ids in the given keyframe order)."""
        for j in sorted(used, reverse=True):
            if j not in self.keyframe_ids:
                raise ValueError(f'resume: keyframe set {j} does not exist ({len(self.keyframe_ids)} sets)')
            pos = self.keyframe_ids.index(j)
            self.scheme.mark_used(pos)
            self.keyframe_ids.pop(pos)

    def take_keyframe_updates(self):
        """Keyframe sets replaced from outside (curriculum_node's ~/set_keyframes); [] turns the scheme off."""
        new_keyframes = self.keyframe_updates() if self.keyframe_updates else None
        if new_keyframes is None:
            return
        jumps = self.keyframe_jumps  # the count goes on across replaced (or switched-off) keyframe sets
        self.scheme = KeyframeScheme(new_keyframes, self.env, self.config, self.rng) if len(new_keyframes) else None
        if self.scheme:
            self.scheme.jumps = jumps
        else:
            self.off_jumps = jumps
        self.keyframes, self.keyframe_ids = list(new_keyframes), list(range(len(new_keyframes)))

    def keyframe_jump(self) -> Optional[List[State]]:
        """Alg. 3: the first remaining Q_j that P_i covers (J(P_i) > 0.3 K, Eq. 5), taken out of R; else None."""
        jump = self.scheme.jump(self.current) if self.scheme else None
        if jump is not None:
            self.keyframe_ids.pop(self.scheme.last_jump_index)
        return jump

    def extend(self) -> Extension:
        """Alg. 2 (with TRLConfig.candidate_budget's bounded retries): K new starts walked x_i steps from P_i.
        A resumed run goes on with the extension it saved (the same x_i: the same N_i and earlier N); while it
        runs, the resume point carries its progress, saved at most every EXTENSION_SAVE_S."""
        progress, self.pending_extension = self.pending_extension, None
        if progress is not None and progress.step_size != self.administrator.step_size_for(self.n_i, self.earlier_n):
            progress = None  # made for another x_i (another config): begin again
        saved_at = [time.monotonic()]

        def save(p: ExtensionProgress):
            if time.monotonic() - saved_at[0] >= EXTENSION_SAVE_S:
                saved_at[0] = time.monotonic()
                self.checkpoint(extension=p.copy())
        # a trainer that can measure candidates side by side (CurriculumService) says so with success_rates
        ext = self.administrator.extend(self.current, self.n_i, self.earlier_n, self.env, self.trainer.success_rate,
                                        self.rng, progress, save if self.on_checkpoint else None, self.last_walk,
                                        getattr(self.trainer, 'success_rates', None))
        self.last_walk = ext.final_step_size  # where TRLConfig.extension_walk 'carry' begins the next one
        return ext

    def extension_or_task(self, ext: Extension):
        """The next phase's starts and source: the extension, or P^task itself when the extension was 'easy', the
        config probes the task start then, and the policy masters it already (the run then ends)."""
        if ext.status == 'easy' and self.config.probe_task_start_when_easy:
            starts = list(self.env.task_start_states())
            rate = float(np.mean([self.trainer.success_rate(s, self.config.success_rollouts) for s in starts]))
            if rate >= self.config.success_upper:
                return starts, 'task'
        return ext.states, 'extension'

    def next_phase(self, states: Sequence[State], source: str, x: int, extension: Optional[Extension] = None):
        """i <- i + 1: P_{i+1} is trained (train_phase) and becomes P_i, with N_i its iterations."""
        self.earlier_n.append(self.n_i)
        self.current = states
        self.n_i = float(self.train_phase(states, source, x, extension).iterations)
        self.checkpoint()

    def retry(self, ext: Extension):
        """A failed extension: P_i is trained again and the iterations add to N_i."""
        self.n_i += self.train_phase(self.current, 'retry', ext.step_size, ext).iterations
        self.checkpoint()

    def train_phase(self, states: Sequence[State], source: str, x: int,
                    extension: Optional[Extension] = None) -> PhaseRecord:
        """Train pi from `states` ('trl': hybrid reward from phase 2 on), then update T with its episodes."""
        cfg, tendency = self.config, self.tendency
        starts = list(states)
        # RCG's replay: about rcg_replay_fraction of the training starts, at least one; none for a fraction of 0
        if cfg.keeps_history and self.history and cfg.rcg_replay_fraction > 0:
            n_old = int(round(cfg.rcg_replay_fraction / (1 - cfg.rcg_replay_fraction) * len(starts)))
            picks = self.rng.integers(len(self.history), size=max(1, n_old))
            starts += [self.history[int(p)] for p in picks]
        if source != 'retry':
            self.replayed = self.last_trained
        if not cfg.keeps_history and self.replayed and cfg.previous_phase_replay > 0:
            f = cfg.previous_phase_replay
            picks = self.rng.integers(len(self.replayed), size=max(1, int(round(f / (1 - f) * len(states)))))
            starts += [self.replayed[int(p)] for p in picks]
        # Phase 1 trains with the environment's reward alone (Alg. 1): the classifier has seen nothing yet.
        index = self.phases_done + 1
        hint_fn = tendency.hints if (cfg.uses_tendency and index > 1) else None
        if self.on_phase_start:
            self.on_phase_start(PhaseStart(index, source, x, len(states), self.keyframe_jumps,
                                           len(self.scheme.remaining) if self.scheme else 0, list(states)))
        result = self.trainer.train_phase(starts, hint_fn, cfg.mastery_threshold)
        if cfg.uses_tendency:
            for episode in result.episodes:
                tendency.add_episode(episode.observations, episode.success)
            if result.episodes or result.episodes_held_remotely:
                tendency.update()  # and the phase's data is dropped inside
        if cfg.keeps_history:
            self.history.extend(states)
        if source != 'retry':
            self.last_trained = list(states)
        record = PhaseRecord(index=index, source=source, size=len(states), step_size=x,
                             iterations=result.iterations, mastered=result.mastered,
                             training_starts=len(starts), history_size=len(self.history),
                             tendency_held=tendency.held_observations if tendency is not None else 0,
                             extension=extension if self.record_states or extension is None
                             else dataclasses.replace(extension, states=[]),
                             states=list(states) if self.record_states else [])
        self.phases.append(record)
        if self.on_phase:
            self.on_phase(record)
        return record

    def checkpoint(self, extension: Optional[ExtensionProgress] = None):
        """After every trained phase (and during an extension, with its progress): the ResumePoint that
        run_curriculum(resume=...) goes on from."""
        if self.on_checkpoint:
            used = [j for j in range(len(self.keyframes or [])) if j not in self.keyframe_ids]
            self.on_checkpoint(ResumePoint(self.phases_done, list(self.current), self.n_i, list(self.earlier_n), used,
                                           self.failures, extension))


def run_curriculum(env: CurriculumEnv, trainer: Trainer, config: TRLConfig, tendency: Optional[Tendency] = None,
                   keyframes: Optional[Sequence[State]] = None,
                   on_phase: Optional[Callable[[PhaseRecord], None]] = None,
                   record_states: bool = False,
                   on_phase_start: Optional[Callable[[PhaseStart], None]] = None,
                   on_checkpoint: Optional[Callable[[ResumePoint], None]] = None,
                   resume: Optional[ResumePoint] = None,
                   keyframe_updates: Optional[Callable[[], Optional[Sequence[State]]]] = None) -> CurriculumResult:
    """Alg. 1 (with Alg. 3's keyframes when given) from the goal, or from `resume`, until P_i meets P^task."""
    return _CurriculumRun(env, trainer, config, tendency, keyframes, on_phase, record_states, on_phase_start,
                          on_checkpoint, resume, keyframe_updates).run()
