"""The small interfaces the TRL loop runs against, so ROS nodes and in-process tests drive the same code.

A `State` is whatever the environment uses to reset (a TaskState-like object, a tuple, an int); the core only
hands it back to the environment and compares `state_vector(state)`s with the kernel of Eq. 1.
"""
import dataclasses
from typing import Any, Callable, List, Optional, Protocol, Sequence

import numpy as np

State = Any
HintFn = Callable[[np.ndarray], np.ndarray]


class CurriculumEnv(Protocol):
    def goal_state(self) -> State:
        """s^g: a state in which the task is accomplished (Assumption 2)."""

    def task_start_states(self) -> Sequence[State]:
        """P^task: where the whole task begins."""

    def sample_nearby(self, state: State, count: int, rng: np.random.Generator) -> List[State]:
        """SampleNearby(s, K): `count` states reached by short random walks from `state`."""

    def random_walk(self, state: State, steps: int, rng: np.random.Generator) -> State:
        """Reset to `state`, take `steps` uniformly random actions, return the state reached."""

    def state_vector(self, state: State) -> np.ndarray:
        """The state as a flat float vector, for the kernel and de-duplication."""


@dataclasses.dataclass
class Episode:
    observations: np.ndarray  # the episode's observations, first = after reset
    success: bool
    start_index: int = -1     # index of the start state in the phase's training set


@dataclasses.dataclass
class PhaseTraining:
    iterations: int           # N_i: training iterations spent in the phase (episodes, for our trainers)
    mastered: bool            # the policy succeeded from >= mastery_threshold of the start set
    episodes: List[Episode]   # labelled episodes of the phase, for the tendency classifier
    # Labelled episodes that went to the tendency trainer another way (the node suite: policy workers submit
    # them to the tendency node themselves); > 0 still means "update the classifier after this phase".
    episodes_held_remotely: int = 0


class Trainer(Protocol):
    def train_phase(self, start_states: Sequence[State], hint_fn: Optional[HintFn],
                    mastery_threshold: float) -> PhaseTraining:
        """Train the policy from these start states until mastered (or the trainer's own budget runs out)."""

    def success_rate(self, state: State, rollouts: int) -> float:
        """SuccessRate(s): fraction of `rollouts` episodes of the current policy from `state` that succeed."""

    # Optional: success_rates(states, rollouts) -> List[float], the SuccessRate of several candidates measured
    # side by side (TRLConfig.candidate_batch); a trainer without it measures them one after another.


class Tendency(Protocol):
    def add_episode(self, observations, success: bool) -> None: ...
    def update(self): ...
    def hints(self, observations) -> np.ndarray: ...
    @property
    def held_observations(self) -> int: ...


class MasteryTracker:
    """Latest outcome per start state of a phase; mastered when >= threshold of *all* starts last succeeded.

    A start that was never tried counts as a failure, so a phase cannot be mastered from a few lucky starts.
    "Latest" is by when the episode began (`order`: the curriculum service passes its ticket serial, handed out
    in order), not by when its outcome came: with many lanes a failing 1,600-step episode reports long after
    a later, quicker success from the same start, and the later episode ran the newer policy.
    """

    def __init__(self, num_starts: int, threshold: float):
        if num_starts < 1:
            raise ValueError(f'MasteryTracker: a phase needs >= 1 start state, got {num_starts}')
        self.latest = np.zeros(num_starts, dtype=bool)
        self.tried = np.zeros(num_starts, dtype=bool)
        self.began = np.full(num_starts, -1, dtype=np.int64)  # order of the episode whose outcome is held
        self.threshold = threshold

    def report(self, start_index: int, success: bool, order: Optional[int] = None) -> None:
        """One outcome from start `start_index`. `order`: when its episode began (larger = later); an outcome
        of an episode that began before the one held is kept out. None: the reports come in the order the
        episodes began (one actor)."""
        if not 0 <= start_index < len(self.latest):
            raise ValueError(f'MasteryTracker: start index {start_index} not in [0, {len(self.latest)})')
        self.tried[start_index] = True
        if order is not None:
            if order < self.began[start_index]:
                return
            self.began[start_index] = order
        self.latest[start_index] = success

    @property
    def success_rate(self) -> float:
        return float(self.latest.mean())

    @property
    def mastered(self) -> bool:
        return self.success_rate >= self.threshold
