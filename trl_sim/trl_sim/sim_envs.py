"""The environments one sim_node hosts (its parameter `envs`), without ROS: their names and their tasks.

envs = 1: one environment, served at the node's own name (~/reset, ~/step, ...) as always. envs = E > 1: E
environments of the same task, environment k served under the namespace env<k> below the node (~/env0/step,
~/env1/step, ...), each a complete driver of its own (its four services, its topics, its latched task spec), so
a learner lane pointed at /trl/worker0/sim_node/env1 sees exactly what it would see of a driver of its own.
Every environment is its own task object, made with the node's `seed` (the same maze layout, the same task)
and reset with seed + k (its own randomness; seed -1 leaves every environment's unseeded).
"""
from typing import List, Optional

from trl_sim.tasks import make_task


def env_namespaces(envs: int) -> List[str]:
    """The namespace of each environment below the node: [''] for one, ['env0', ..., 'env<E-1>'] for E > 1."""
    return [''] if envs == 1 else [f'env{k}' for k in range(envs)]


def reset_seed(seed: int, k: int) -> Optional[int]:
    """The reset seed of environment k (seed < 0: None, unseeded)."""
    return None if seed < 0 else seed + k


def make_envs(config) -> list:
    """The node's tasks (a SimNodeConfig), each reset with its own seed (see the module's text)."""
    tasks = []
    for k in range(config.envs):
        task = make_task(config.task, seed=None if config.seed < 0 else config.seed,
                         max_steps=config.max_steps or None)
        task.reset(reset_seed(config.seed, k))
        tasks.append(task)
    return tasks
