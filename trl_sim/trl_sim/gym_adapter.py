"""A gymnasium.Env over any trl_sim task, for users of the Gymnasium ecosystem.

reset(seed=..., options={'state': TaskState}) starts at the task start or at an arbitrary state (Assumption 1);
step returns (obs, reward, terminated, truncated, info) with the reward terms in info['reward_terms'].
"""
import gymnasium
import numpy as np
from gymnasium import spaces

from trl_sim.maze import OUTSIDE


class TaskGymEnv(gymnasium.Env):
    metadata = {'render_modes': []}

    def __init__(self, task):
        super().__init__()
        self.task = task
        spec = task.observation_spec
        if spec.encoding == 'mono8':
            self.observation_space = spaces.Box(0, OUTSIDE, spec.shape, dtype=np.uint8)
        elif spec.encoding == 'rgb8':
            self.observation_space = spaces.Box(0, 255, spec.shape, dtype=np.uint8)
        else:
            # depth in metres, up to the camera's far plane
            self.observation_space = spaces.Box(0.0, getattr(task, 'depth_far', np.inf), spec.shape, dtype=np.float32)
        self.action_space = spaces.Discrete(task.action_spec.num_actions)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        start = (options or {}).get('state')
        obs = self.task.reset(seed) if start is None else self.task.set_state(start)
        return obs, {'state': self.task.get_state()}

    def step(self, action):
        result = self.task.step(int(action))
        return (result.observation, result.reward, result.terminated, result.truncated,
                {'reward_terms': result.reward_terms})
