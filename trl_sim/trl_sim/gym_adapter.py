"""A gymnasium.Env over any trl_sim task, for users of the Gymnasium ecosystem (SB3, CleanRL, ...).

    env = TaskGymEnv(trl_sim.tasks.make_task('maze7'), render_mode='rgb_array')   # any task object
    env = make_env('maze7')                       # a task by its registry name, with the registry's defaults

The ids trl/<task>-v0, each the task that `trl train <task>` runs (its config's layout seed and step limit),
are trl_tools.gym_envs's: `import trl_tools.gym_envs; gymnasium.make('trl/maze7-v0')`.

reset(seed=..., options={'state': TaskState}) starts at the task start or at an arbitrary state (Assumption 1);
step returns (obs, reward, terminated, truncated, info) with the reward terms in info['reward_terms'].

Observations are images with a channel axis, height x width x channels, as SB3's CnnPolicy and most CNN code
expect: rgb8 tasks uint8 HxWx3; a maze's mono8 cell codes uint8 HxWx1 (0 free, 1 wall, 2 exit, 3 agent,
4 outside: SB3 divides uint8 images by 255, so a CNN sees small values; an MlpPolicy sees the codes); depth
float32 HxWx1 in metres (SB3 treats a float image as a vector unless told otherwise). render_mode 'rgb_array'
returns the camera image as uint8 RGB: the image itself for rgb8 tasks, a coloured map of a maze's cells, depth
as grey (near bright, up to the camera's far plane).
"""
import gymnasium
import numpy as np
from gymnasium import spaces

from trl_sim import tasks
from trl_sim.maze import OUTSIDE

# a maze's cell codes as colours for render(): free, wall, exit, agent, outside
MAZE_COLOURS = np.array([[255, 255, 255], [40, 40, 40], [40, 170, 60], [220, 50, 40], [150, 150, 150]], np.uint8)


class TaskGymEnv(gymnasium.Env):
    metadata = {'render_modes': ['rgb_array'], 'render_fps': 10}

    def __init__(self, task, render_mode=None):
        super().__init__()
        if render_mode not in (None, 'rgb_array'):
            raise ValueError(f"render_mode {render_mode!r}: None or 'rgb_array'")
        self.task, self.render_mode = task, render_mode
        spec = task.observation_spec
        self.encoding = spec.encoding
        shape = tuple(spec.shape) if len(spec.shape) == 3 else tuple(spec.shape) + (1,)
        if spec.encoding == 'mono8':
            self.observation_space = spaces.Box(0, OUTSIDE, shape, dtype=np.uint8)
        elif spec.encoding == 'rgb8':
            self.observation_space = spaces.Box(0, 255, shape, dtype=np.uint8)
        else:
            # depth in metres, up to the camera's far plane
            self.observation_space = spaces.Box(0.0, getattr(task, 'depth_far', np.inf), shape, dtype=np.float32)
        self.action_space = spaces.Discrete(task.action_spec.num_actions)
        self._last = None

    def _obs(self, image) -> np.ndarray:
        self._last = image
        return image if image.ndim == 3 else image[..., None]

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        start = (options or {}).get('state')
        obs = self.task.reset(seed) if start is None else self.task.set_state(start)
        return self._obs(obs), {'state': self.task.get_state()}

    def step(self, action):
        result = self.task.step(int(action))
        return (self._obs(result.observation), result.reward, result.terminated, result.truncated,
                {'reward_terms': result.reward_terms})

    def render(self):
        if self.render_mode != 'rgb_array':
            return None
        image = self.task.observe() if self._last is None else self._last
        if self.encoding == 'rgb8':
            return np.ascontiguousarray(image)
        if self.encoding == 'mono8':
            return MAZE_COLOURS[np.clip(image, 0, OUTSIDE)]
        far = float(getattr(self.task, 'depth_far', 0.0)) or float(np.max(image)) or 1.0
        grey = (255 * (1.0 - np.clip(image / far, 0.0, 1.0))).astype(np.uint8)
        return np.repeat(grey[..., None], 3, axis=-1)


def make_env(task: str = 'maze7', seed=None, max_steps=None, render_mode=None) -> TaskGymEnv:
    """A fresh task from the registry (trl_sim.tasks) by name, with the registry's defaults where `seed` and
    `max_steps` are None (not a `trl train` config's: trl_tools.gym_envs has those)."""
    return TaskGymEnv(tasks.make_task(task, seed=seed, max_steps=max_steps), render_mode=render_mode)
