"""trl/<task>-v0 (trl_tools.gym_envs): every shipped task is registered, passes Gymnasium's env checker made by
its id, and is the task `trl train <task>` runs: the config's layout seed and step limit, not the registry's
defaults."""
import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import trl_tools.gym_envs  # noqa: F401 (registers trl/<task>-v0)
from trl_sim.maze import Maze
from trl_sim.tasks import make_task
from trl_tools import launch_plan
from trl_tools.gym_envs import REGISTERED, sim_config


def test_every_shipped_task_is_registered_and_each_id_names_a_shipped_config():
    assert all(f'trl/{name}-v0' in gymnasium.registry for name in REGISTERED)
    assert set(REGISTERED) <= set(launch_plan.known_tasks())


@pytest.mark.parametrize('name,shape,dtype', [('maze7', (9, 9, 1), np.uint8), ('grasp', (64, 64, 1), np.float32),
                                              ('conveyance', (64, 64, 3), np.uint8),
                                              ('pick_and_place', (32, 160, 3), np.uint8)])
def test_made_by_its_id_it_passes_gymnasiums_env_checker_with_hwc_images(name, shape, dtype):
    """Made through Gymnasium's registry (the adapter itself, render included: trl_sim/test/test_gym_adapter.py)."""
    env = gymnasium.make(f'trl_tools.gym_envs:trl/{name}-v0')
    assert env.observation_space.shape == shape and env.observation_space.dtype == dtype
    check_env(env.unwrapped)
    env.close()


def test_trl_maze7_is_the_maze_trl_train_maze7_runs_not_the_registrys_default():
    """maze7.yaml: layout seed 3, 100 steps; the registry's maze7 by itself: seed 7, 10 N^2 = 490 steps."""
    task = gymnasium.make('trl/maze7-v0').unwrapped.task
    assert np.array_equal(task.grid, Maze(7, 100, layout_seed=3).grid) and task.max_steps == 100
    default = make_task('maze7')
    assert not np.array_equal(task.grid, default.grid) and default.max_steps == 490


@pytest.mark.parametrize('name', [n for n in REGISTERED if n.startswith('maze')])
def test_each_maze_id_has_its_configs_layout_and_step_limit(name):
    sim = sim_config(name)
    task = gymnasium.make(f'trl/{name}-v0').unwrapped.task
    want = make_task(name, seed=None if sim.seed < 0 else sim.seed, max_steps=sim.max_steps or None)
    assert np.array_equal(task.grid, want.grid) and task.max_steps == want.max_steps
    assert sim.max_steps in (0, task.max_steps)  # the config's limit, where it sets one
    assert task.name == name


def test_an_unknown_task_names_the_known_ones():
    with pytest.raises(ValueError, match="unknown task 'maze8'; known tasks: .*maze7"):
        trl_tools.gym_envs.make_env('maze8')
