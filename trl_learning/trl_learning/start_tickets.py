"""What an A3C worker is told about the start of its next episode, the source that tells it, and the sink told
how each episode ended (no rclpy).

A `StartTicket` is one start handed out: the curriculum's (trl_learning.curriculum_service), the task start, a
demonstration's state. The worker begins its episode from `state`, truncates it at `max_steps` when that is set
(a candidate being measured, Alg. 2), learns nothing from it when it is `measure_only`, and its outcome carries
`start_id` and `phase_index` back to whoever counts it: an `EpisodeSink`. Both engines hand the same tickets to
the same workers and take their outcomes the same way: the node suite over SampleStart / ReportOutcome
(trl_learning.ros.workers), the embedded engine over a pipe (trl_learning.local_links).
"""
import dataclasses
from typing import Any, List, Optional, Protocol

import numpy as np


@dataclasses.dataclass(frozen=True)
class StartTicket:
    start_id: int          # 0: no ticket to report (the task start without a curriculum)
    state: Any = None      # what the environment's reset_to takes; None: the task start
    phase_index: int = 0   # the curriculum phase the episode counts for (0: none)
    max_steps: int = 0     # the episode's own step limit; 0: the task's alone
    measure_only: bool = False  # True: the episode measures the policy, no update learns from it (Alg. 2's
    #                             SuccessRate rollouts with CurriculumNodeConfig.candidate_rollouts_train off)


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
