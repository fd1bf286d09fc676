"""A driver that meets the contract (a sim_node, or a robot's driver) as a gymnasium.Env, so that a stock SB3 or
CleanRL algorithm trains through ROS 2 on it, as TRL's workers do:

    env = DriverGymEnv('/trl/worker0/sim_node')          # or '/robot0/driver'
    model = stable_baselines3.PPO('MlpPolicy', env).learn(20_000)

The spaces come from the driver's latched ~/task_spec; reset is the driver's ~/reset (seeded when Gymnasium
passes a seed) or, with options={'state': a trl_common TaskState}, its ~/set_state; step is its ~/step. Calls go
through a ServiceLink (retries, request ids; trl_common.ros.service_link); a refusal is a DriverRefused naming
the service. Observations are as trl_sim.gym_adapter gives them in-process: images with a channel axis, a
maze's cell codes uint8 HxWx1 (0..4), rgb8 uint8 HxWx3, depth float32 HxWx1 in metres.
"""
from typing import Optional

import gymnasium
import numpy as np
from gymnasium import spaces

MAZE_CODE_MAX = 4  # free, wall, exit, agent, outside: the observation_encoding maze_codes


class DriverGymEnv(gymnasium.Env):
    metadata = {'render_modes': []}

    def __init__(self, prefix: str, timeout_s: float = 30.0, node_name: str = 'driver_gym_env'):
        from trl_common.ros.driver_client import DriverClient
        from trl_common.ros.service_link import ServiceLink
        from trl_common.ros.task_spec import receive_task_spec
        super().__init__()
        self.link = ServiceLink(node_name, timeout_s)
        try:
            self.driver = DriverClient(self.link, prefix)
            self.task_spec = receive_task_spec(self.link.node, self.link.executor,
                                               f'{self.driver.prefix}/task_spec', timeout_s)
        except Exception:
            self.link.close()
            raise
        shape = tuple(self.task_spec.observation_shape)
        shape = shape if len(shape) == 3 else shape + (1,)
        if self.task_spec.learner_image == '32FC1':
            self.observation_space = spaces.Box(0.0, np.inf, shape, dtype=np.float32)
        else:
            high = MAZE_CODE_MAX if self.task_spec.observation_encoding == 'maze_codes' else 255
            self.observation_space = spaces.Box(0, high, shape, dtype=np.uint8)
        self.action_space = spaces.Discrete(self.task_spec.num_actions)

    def _obs(self, observation) -> np.ndarray:
        from trl_common.ros.convert import image_from_msg
        image = image_from_msg(observation.image)
        image = image if image.ndim == 3 else image[..., None]
        return image.astype(self.observation_space.dtype, copy=False)

    def reset(self, *, seed: Optional[int] = None, options=None):
        super().reset(seed=seed)
        start = (options or {}).get('state')
        if start is None:
            response = self.driver.reset(seed=seed)
            return self._obs(response.observation), {'state': response.state}
        from trl_common.ros.convert import state_to_msg
        response = self.driver.set_state(state_to_msg(start))
        return self._obs(response.observation), {'state': start}

    def step(self, action):
        r = self.driver.step(int(action))
        terms = dict(zip(r.reward.names, (float(v) for v in r.reward.values)))
        return self._obs(r.observation), float(r.reward.total), bool(r.terminated), bool(r.truncated), \
            {'reward_terms': terms}

    def close(self) -> None:
        if self.link is not None:
            self.link.close()
            self.link = None
