"""The Gymnasium adapter: Gymnasium's own env checker (render included), images with a channel axis, render's
RGB images, terminated kept apart from truncated. The ids trl/<task>-v0: trl_tools/test/test_gym_envs.py."""
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from trl_sim.gym_adapter import TaskGymEnv, make_env
from trl_sim.maze import Maze, solve


@pytest.mark.parametrize('name,shape,dtype', [('maze7', (9, 9, 1), np.uint8), ('grasp', (64, 64, 1), np.float32),
                                              ('conveyance', (64, 64, 3), np.uint8),
                                              ('pick_and_place', (32, 160, 3), np.uint8)])
def test_made_by_name_it_passes_gymnasiums_env_checker_with_hwc_images(name, shape, dtype):
    env = make_env(name, render_mode='rgb_array')
    assert env.observation_space.shape == shape and env.observation_space.dtype == dtype
    check_env(env)
    obs, _ = env.reset(seed=0)
    assert obs.shape == shape and obs.dtype == dtype
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3 and frame.shape[:2] == shape[:2]
    assert frame.std() > 0  # a picture, not a blank
    env.close()


def test_render_shows_the_maze_and_the_camera_image():
    maze = Maze(7, 50, layout_seed=3)
    env = TaskGymEnv(maze, render_mode='rgb_array')
    obs, _ = env.reset(seed=0)
    frame = env.render()
    agent = np.argwhere(obs[..., 0] == 3)
    assert len(agent) == 1 and tuple(frame[tuple(agent[0])]) == (220, 50, 40)  # the agent's cell, red
    from trl_sim.tasks import make_task
    conveyance = TaskGymEnv(make_task('conveyance'), render_mode='rgb_array')
    image, _ = conveyance.reset(seed=0)
    assert np.array_equal(conveyance.render(), image)  # rgb8: the camera image itself
    assert TaskGymEnv(maze).render() is None  # no render_mode: nothing
    with pytest.raises(ValueError, match="render_mode 'human'"):
        TaskGymEnv(maze, render_mode='human')


def test_reset_to_an_arbitrary_state_and_reach_the_goal():
    maze = Maze(7, 50, layout_seed=3)
    env = TaskGymEnv(maze)
    obs, info = env.reset(options={'state': maze.cell_state(6, 2)})
    assert info['state'].extra_values[:2] == [6.0, 2.0]
    maze_actions = solve(maze)
    for a in maze_actions:
        obs, reward, terminated, truncated, info = env.step(a)
    assert terminated and not truncated and reward == 1.0 and info['reward_terms'] == {'task': 1.0}


def test_truncation_is_reported_as_truncated():
    env = TaskGymEnv(Maze(7, 2, layout_seed=3))
    env.reset(seed=0)
    env.step(0)
    *_, terminated, truncated, _ = env.step(0)
    assert truncated and not terminated
    assert env.observation_space.contains(env.reset()[0])
    assert isinstance(env.reset()[0], np.ndarray)
