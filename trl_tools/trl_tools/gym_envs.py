"""trl/<task>-v0 for Gymnasium (SB3, CleanRL, ...): each id is exactly the task that `trl train <task>` runs.

    import gymnasium, trl_tools.gym_envs        # importing the module registers trl/<task>-v0
    env = gymnasium.make('trl/maze7-v0', render_mode='rgb_array')
    # or without the import: gymnasium.make('trl_tools.gym_envs:trl/maze7-v0')

The task comes from the shipped config's sim_node section (trl_tools/config/<task>.yaml: a maze's layout seed
and step limit, a MuJoCo task's seed), made as a sim node with those parameters makes it (trl_sim.sim_envs), so
a Gymnasium learner and `trl train` meet the same maze. The adapter itself, for any task object, is
trl_sim.gym_adapter.TaskGymEnv.
"""
import dataclasses

import gymnasium

from trl_sim.gym_adapter import TaskGymEnv
from trl_sim.sim_config import SimNodeConfig
from trl_tools import launch_plan

# the shipped task configs trl/<task>-v0 is registered for
REGISTERED = ('maze7', 'maze11', 'maze40', 'maze100', 'grasp', 'conveyance', 'pick_and_place')


def sim_config(task: str) -> SimNodeConfig:
    """The sim node's parameters of `trl train <task>` (a shipped config's name, or a config file's path)."""
    return launch_plan.task_config(task).typed(SimNodeConfig, 'sim_node').validate()


def make_env(task: str, render_mode=None) -> TaskGymEnv:
    """The entry point of trl/<task>-v0: the task of sim_config(task), one environment."""
    from trl_sim.sim_envs import make_envs
    return TaskGymEnv(make_envs(dataclasses.replace(sim_config(task), envs=1))[0], render_mode=render_mode)


def register_envs() -> None:
    for name in REGISTERED:
        env_id = f'trl/{name}-v0'
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point='trl_tools.gym_envs:make_env', kwargs={'task': name})


register_envs()
