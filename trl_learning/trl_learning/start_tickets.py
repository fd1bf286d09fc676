"""What an A3C worker is told about the start of its next episode, the source that tells it, and the sink told
how each episode ended (no rclpy).

A `StartTicket` is one start handed out: the curriculum's (trl_learning.curriculum_service), the task start, a
demonstration's state. The worker begins its episode from `state`, truncates it at `max_steps` when that is set
(a candidate being measured, Alg. 2), learns from it as its `learning` says (LEARNINGS), and its outcome carries
`start_id` and `phase_index` back to whoever counts it: an `EpisodeSink`. Both engines hand the same tickets to
the same workers and take their outcomes the same way: the node suite over SampleStart / ReportOutcome
(trl_learning.ros.workers), the embedded engine over a pipe (trl_learning.local_links).
"""
import dataclasses
from typing import Any, List, Optional, Protocol

import numpy as np

LEARNINGS = ('all', 'none', 'gains', 'actor_gains')
"""What an update takes from an episode (StartTicket.learning; SampleStart.srv's LEARN_* constants, in this
order). 'all': an ordinary A3C episode. 'none': no update learns from it (it only measures the policy). 'gains':
its steps enter the policy-gradient term only where their advantage is positive (self-imitation, Oh et al.
2018), and not the entropy bonus; the critic learns from all of them. 'actor_gains': as 'gains', and the
critic learns from none of them. The curriculum sets the last three on a candidate's SuccessRate episodes only
(CurriculumNodeConfig.candidate_learning)."""


@dataclasses.dataclass(frozen=True)
class StartTicket:
    start_id: int          # 0: no ticket to report (the task start without a curriculum)
    state: Any = None      # what the environment's reset_to takes; None: the task start
    phase_index: int = 0   # the curriculum phase the episode counts for (0: none)
    max_steps: int = 0     # the episode's own step limit; 0: the task's alone
    learning: str = 'all'  # what an update takes from the episode: one of LEARNINGS

    def __post_init__(self):
        if self.learning not in LEARNINGS:
            raise ValueError(f'StartTicket.learning = {self.learning!r}: one of {", ".join(LEARNINGS)}')


TASK_START = StartTicket(0)


class StartSource(Protocol):
    def sample(self, rng: np.random.Generator) -> StartTicket:
        """The next episode's start (a worker's own generator, for sources that draw)."""


class EpisodeSink:
    """Told about every finished episode (a3c.EpisodeOutcome, its ticket's start_id and phase_index in it), in
    the worker process. `needs_observations`: keep the episode's observations (first = after reset) for it;
    False spares the memory. This base ignores them (plain A3C without a curriculum)."""

    needs_observations = False

    def on_episode(self, outcome, observations: Optional[List[np.ndarray]]) -> None:
        pass
