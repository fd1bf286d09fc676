"""The Gymnasium adapter passes Gymnasium's own env checker and keeps terminated apart from truncated."""
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from trl_sim.gym_adapter import TaskGymEnv
from trl_sim.maze import Maze, solve


@pytest.mark.parametrize('name', ['maze7', 'grasp', 'conveyance', 'pick_and_place'])
def test_passes_gymnasiums_env_checker(name):
    from trl_sim.tasks import make_task
    task = Maze(7, 50, layout_seed=3) if name == 'maze7' else make_task(name)
    check_env(TaskGymEnv(task), skip_render_check=True)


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
