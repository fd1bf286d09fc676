"""The hybrid reward of Tendency RL (paper Eq. 3), with the revisit rule of Eq. 1-2.

r(s) = lambda T(s) + r_f(s) for the state s the agent arrives at, except that a revisited state (rho > 0.9 over
the d most recent frames of the episode) earns no tendency term (or, with TRLConfig.revisited_tendency
'penalty', only a negative one). Terms are kept apart ('task' = r_f,
'tendency' = lambda T(s)) so logs and bags show both.

Hints are fetched for a whole rollout in one call (`hint_fn(batch) -> hints`): in-process that is the
classifier, behind the policy node it is one EvaluateTendency service call per rollout.
"""
import dataclasses
from typing import Callable, Optional

import numpy as np

from trl_learning.kernel import RevisitDetector
from trl_learning.trl_config import TRLConfig

HintFn = Callable[[np.ndarray], np.ndarray]


@dataclasses.dataclass
class RewardTerms:
    task: np.ndarray
    tendency: np.ndarray
    revisited: np.ndarray

    @property
    def total(self) -> np.ndarray:
        return self.task + self.tendency


class HybridReward:
    """One per environment (worker): it keeps the episode's revisit window."""

    def __init__(self, config: TRLConfig, max_episode_steps: int, hint_fn: Optional[HintFn] = None,
                 observation_encoding: Optional[str] = None):
        """`observation_encoding` (networks.encode_observation): what the revisit kernel compares. Maze cell
        codes must be one-hot ('maze_codes'): scaled as grey levels (0..4 / 255) every view would look the same
        and every step would count as a revisit. None: kernel.normalise (uint8 / 255, floats as they are)."""
        config.validate()
        self.encoding = observation_encoding
        if config.uses_tendency and hint_fn is None:
            raise ValueError(f'variant {config.variant!r} uses the tendency reward: give a hint_fn')
        self.config = config
        self.hint_fn = hint_fn if config.uses_tendency else None
        self.detector = RevisitDetector(config.revisit_window(max_episode_steps), config.kernel_sigma,
                                        config.kernel_delta, config.revisit_threshold)

    def _kernel_input(self, obs):
        if self.encoding is None:
            return obs
        from trl_learning.networks import encode_observation
        return encode_observation(obs, self.encoding)

    def start_episode(self, first_observation=None, kernel_input=None) -> None:
        """Clear the revisit window; the reset observation, if given, is the first frame of it.
        `kernel_input`: that frame already encoded with this shaper's encoding (the worker encodes each frame
        once, for its network and for this kernel)."""
        self.detector.reset()
        if kernel_input is not None:
            self.detector.observe(kernel_input)
        elif first_observation is not None:
            self.detector.observe(self._kernel_input(first_observation))

    def shape(self, next_observations, task_rewards, kernel_inputs=None, hints=None,
              terminated: bool = False) -> RewardTerms:
        """Terms for a rollout segment: next_observations[t] is the state reached by step t; `kernel_inputs`,
        if given, the same frames already encoded with this shaper's encoding; `hints`, if given, hint_fn's
        answer for next_observations, fetched by the caller (with other lanes' in one call). `terminated` (the
        segment ends in a terminal state) changes nothing here: Eq. 3's tendency term is of the state reached,
        terminal or not (the shapers' common signature: PBRS's potential is 0 there)."""
        task = np.asarray(task_rewards, dtype=np.float64)
        obs = np.asarray(next_observations)
        if len(obs) != len(task) or (kernel_inputs is not None and len(kernel_inputs) != len(task)):
            raise ValueError(f'hybrid reward: {len(obs)} observations for {len(task)} task rewards')
        frames = kernel_inputs if kernel_inputs is not None else [self._kernel_input(o) for o in obs]
        revisited = np.array([self.detector.observe(f) for f in frames], dtype=bool)
        tendency = np.zeros_like(task)
        if self.hint_fn is not None and len(obs):
            hints = np.asarray(self.hint_fn(obs) if hints is None else hints, dtype=np.float64)
            if hints.shape != task.shape:
                raise ValueError(f'hybrid reward: hint_fn gave {hints.shape} hints for {task.shape} steps')
            tendency = self.config.tendency_scale * hints
            # a revisited state earns nothing (the paper), or only its penalty (TRLConfig.revisited_tendency)
            kept = np.minimum(tendency, 0.0) if self.config.revisited_tendency == 'penalty' else 0.0
            tendency = np.where(revisited, kept, tendency)
        return RewardTerms(task=task, tendency=tendency, revisited=revisited)
