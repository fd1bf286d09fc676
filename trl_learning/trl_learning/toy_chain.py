"""A toy task for the TRL core: a chain MDP and a tabular Q-learning trainer, both real, both small.

States 0 .. length-1, goal at length-1, task start at 0. Actions: 0 = left, 1 = right (a move off the end leaves
the agent in place); with probability `slip` a step moves left whatever the action (a slippery slope). Reward 1
on reaching the goal, else 0; max_steps per episode. The slip is what makes the toy a curriculum problem: random
behaviour drifts away from the goal, so the success rate falls off with distance from what the policy has learned
(with no slip, diffusion alone solves every state near the frontier and no candidate is ever "hard enough"). The
observation of a state is its one-hot vector (what the tendency classifier and the revisit kernel see). Under
uniformly random actions all states communicate (Assumption 3).

`state_padding` appends that many zeros to each state vector: the memory benchmark uses it to give states the
size of a real simulator snapshot, so a curriculum that keeps its history (RCG) shows it in resident memory.
"""
from typing import List, Optional, Sequence

import numpy as np

from trl_learning.curriculum_api import Episode, HintFn, MasteryTracker, PhaseTraining
from trl_learning.hybrid_reward import HybridReward
from trl_learning.trl_config import TRLConfig


class ChainMDP:
    def __init__(self, length: int = 16, max_steps: int = 80, slip: float = 0.3, nearby_steps: int = 2,
                 state_padding: int = 0):
        if length < 2 or max_steps < 1 or nearby_steps < 1 or state_padding < 0 or not 0 <= slip < 0.5:
            raise ValueError('ChainMDP: length >= 2, max_steps >= 1, 0 <= slip < 0.5, nearby_steps >= 1, '
                             'state_padding >= 0')
        self.length, self.max_steps, self.slip, self.nearby_steps, self.state_padding = \
            length, max_steps, slip, nearby_steps, state_padding

    # ------------------------------------------------------------------- dynamics
    def step(self, state: int, action: int, rng: np.random.Generator):
        if self.slip and rng.random() < self.slip:
            action = 0
        nxt = min(self.length - 1, state + 1) if action == 1 else max(0, state - 1)
        done = nxt == self.length - 1
        return nxt, (1.0 if done else 0.0), done

    def observation(self, state: int) -> np.ndarray:
        obs = np.zeros(self.length, dtype=np.float32)
        obs[state] = 1.0
        return obs

    # ------------------------------------------------------- CurriculumEnv protocol
    def goal_state(self) -> int:
        return self.length - 1

    def task_start_states(self) -> List[int]:
        return [0]

    def random_walk(self, state: int, steps: int, rng: np.random.Generator) -> int:
        for _ in range(steps):
            state, _, _ = self.step(state, int(rng.integers(2)), rng)
        return state

    def sample_nearby(self, state: int, count: int, rng: np.random.Generator) -> List[int]:
        return [self.random_walk(state, self.nearby_steps, rng) for _ in range(count)]

    def state_vector(self, state) -> np.ndarray:
        if isinstance(state, (bool, np.bool_)) or not isinstance(state, (int, np.integer)):
            raise ValueError(f'ChainMDP: a state is an int cell index, got {state!r}')
        if not 0 <= state < self.length:
            raise ValueError(f'ChainMDP: state {state} outside [0, {self.length})')
        vec = np.zeros(1 + self.state_padding)
        vec[0] = state
        return vec


class TabularQTrainer:
    """Q-learning with an epsilon-greedy behaviour policy; the same policy measures SuccessRate.

    An episode is one training iteration. A phase ends when the MasteryTracker says the policy succeeded from
    >= mastery_threshold of the start set, or after max_episodes_per_phase.
    """

    def __init__(self, env: ChainMDP, config: Optional[TRLConfig] = None, epsilon: float = 0.2,
                 learning_rate: float = 0.5, gamma: float = 0.95, max_episodes_per_phase: int = 2000, seed: int = 0):
        self.config = (config or TRLConfig()).validate()
        self.env, self.epsilon, self.learning_rate, self.gamma = env, epsilon, learning_rate, gamma
        self.max_episodes_per_phase = max_episodes_per_phase
        self.q = np.zeros((env.length, 2))
        self.rng = np.random.default_rng(seed)

    def _act(self, state: int) -> int:
        if self.rng.random() < self.epsilon or self.q[state, 0] == self.q[state, 1]:
            return int(self.rng.integers(2))
        return int(np.argmax(self.q[state]))

    def run_episode(self, start: int, hint_fn: Optional[HintFn] = None, learn: bool = True) -> Episode:
        state, observations, transitions, success = start, [self.env.observation(start)], [], False
        for _ in range(self.env.max_steps):
            action = self._act(state)
            nxt, reward, done = self.env.step(state, action, self.rng)
            transitions.append((state, action, reward, nxt, done))
            observations.append(self.env.observation(nxt))
            state = nxt
            if done:
                success = True
                break
        observations = np.stack(observations)
        if learn:
            rewards = np.array([t[2] for t in transitions])
            if hint_fn is not None:  # Eq. 3 with the revisit rule, exactly as the A3C learner gets it
                shaper = HybridReward(self.config, self.env.max_steps, hint_fn)
                shaper.start_episode(observations[0])
                rewards = shaper.shape(observations[1:], rewards).total
            for (s, a, _, s2, done), r in zip(transitions, rewards):
                target = r + (0.0 if done else self.gamma * self.q[s2].max())
                self.q[s, a] += self.learning_rate * (target - self.q[s, a])
        return Episode(observations=observations, success=success)

    def train_phase(self, start_states: Sequence[int], hint_fn: Optional[HintFn],
                    mastery_threshold: float) -> PhaseTraining:
        tracker = MasteryTracker(len(start_states), mastery_threshold)
        episodes = []
        for iteration in range(1, self.max_episodes_per_phase + 1):
            idx = int(self.rng.integers(len(start_states)))
            episode = self.run_episode(start_states[idx], hint_fn)
            episode.start_index = idx
            episodes.append(episode)
            tracker.report(idx, episode.success)
            if tracker.mastered:
                return PhaseTraining(iteration, True, episodes)
        return PhaseTraining(self.max_episodes_per_phase, False, episodes)

    def success_rate(self, state: int, rollouts: int) -> float:
        return float(np.mean([self.run_episode(state, learn=False).success for _ in range(rollouts)]))
