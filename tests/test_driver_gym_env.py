"""A driver as a gymnasium.Env (trl_learning.ros.driver_gym_env.DriverGymEnv) over a real sim_node: Gymnasium's
env checker passes, it is step for step the in-process trl/maze7-v0 (the same maze, observations, rewards and
ends), a refused state is a DriverRefused naming the service, and SB3's PPO learns maze7 through ROS 2 exactly
as it learns it in-process (same seed: the same final policy's success), at the speed printed."""
import time

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import trl_tools.gym_envs  # noqa: F401 (registers trl/<task>-v0)
from helpers.gym_success import success_rate
from helpers.ros_proc import REPO, start_process, stop_process
from trl_tools.gym_envs import sim_config

pytestmark = pytest.mark.ros
SIM = str(REPO / 'ros2_ws/install/trl_sim/lib/trl_sim/sim_node')


@pytest.fixture
def maze7_node(tmp_path):
    """A sim_node with trl train maze7's parameters, hosting `envs` environments."""
    procs = []

    def start(envs=1):
        sim = sim_config('maze7')
        procs.append(start_process([SIM, '--ros-args', '-p', 'task:=maze7', '-p', f'seed:={sim.seed}', '-p',
                                    f'max_steps:={sim.max_steps}', '-p', f'envs:={envs}', '-r', '__ns:=/gym'],
                                   tmp_path / 'sim.log'))
        return '/gym/sim_node'
    yield start
    for p in procs:
        assert stop_process(p) == 0, (tmp_path / 'sim.log').read_text()


def test_it_passes_gymnasiums_checker_and_is_step_for_step_the_in_process_maze(maze7_node):
    from trl_learning.ros.driver_gym_env import DriverGymEnv
    env = DriverGymEnv(maze7_node())
    try:
        local = gymnasium.make('trl/maze7-v0').unwrapped
        assert env.observation_space == local.observation_space and env.action_space == local.action_space
        check_env(env)
        rng = np.random.default_rng(0)
        for episode in range(2):
            ours, _ = env.reset(seed=episode)
            theirs, _ = local.reset(seed=episode)
            assert np.array_equal(ours, theirs) and ours.dtype == theirs.dtype
            for _ in range(150):
                a = int(rng.integers(4))
                o1, r1, te1, tr1, info = env.step(a)
                o2, r2, te2, tr2, _ = local.step(a)
                assert np.array_equal(o1, o2) and (r1, te1, tr1) == (r2, te2, tr2)
                assert info['reward_terms'] == {'task': r1}
                if te1 or tr1:
                    break
            assert te1 or tr1  # 100 steps: the episode ended as the local one did
    finally:
        env.close()


def test_a_state_the_driver_refuses_is_a_driver_refused_naming_set_state(maze7_node):
    from trl_common.ros.driver_client import DriverRefused
    from trl_common.task_types import TaskState
    from trl_learning.ros.driver_gym_env import DriverGymEnv
    env = DriverGymEnv(maze7_node())
    try:
        from trl_sim.maze import FREE
        grid = gymnasium.make('trl/maze7-v0').unwrapped.task.grid
        r, c = np.argwhere(grid != FREE)[0]
        wall = TaskState(extra_names=['row', 'col', 'steps'], extra_values=[float(r), float(c), 0.0])
        with pytest.raises(DriverRefused, match=r'/gym/sim_node/set_state refused: .*wall'):
            env.reset(options={'state': wall})
        r, c = np.argwhere(grid == FREE)[0]
        obs, _ = env.reset(options={'state': TaskState(extra_names=['row', 'col', 'steps'],
                                                       extra_values=[float(r), float(c), 0.0])})
        assert obs.shape == (9, 9, 1)
    finally:
        env.close()


def test_a_driver_that_is_not_there_is_named_within_the_timeout():
    from trl_common.ros.service_link import ServiceError
    from trl_learning.ros.driver_gym_env import DriverGymEnv
    with pytest.raises(ServiceError, match='/nobody/driver/task_spec: no task spec within 1.0 s'):
        DriverGymEnv('/nobody/driver', timeout_s=1.0)


@pytest.mark.slow  # ~1 min: 20,000 steps through ROS 2 and as many in-process
def test_sb3_ppo_learns_maze7_through_ros_exactly_as_in_process(maze7_node, tmp_path, monkeypatch):
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from trl_learning.ros.driver_gym_env import DriverGymEnv
    monkeypatch.setenv('SB3_LOGDIR', str(tmp_path / 'sb3'))
    torch.set_num_threads(1)
    node = maze7_node(envs=4)
    ros_envs = [DriverGymEnv(f'{node}/env{k}', node_name=f'gym_env{k}') for k in range(4)]
    try:
        results = {}
        for where, make in (('ros', lambda i: ros_envs[i]), ('in-process', lambda i: gymnasium.make('trl/maze7-v0'))):
            envs = [make(i) for i in range(4)]
            vec = make_vec_env(lambda i=iter(envs): next(i), n_envs=4, seed=0)
            model = PPO('MlpPolicy', vec, n_steps=256, batch_size=256, learning_rate=1e-3, ent_coef=0.01, seed=0,
                        verbose=0)
            t0 = time.perf_counter()
            model.learn(20_000)
            wall = time.perf_counter() - t0
            results[where] = (success_rate(model), wall)
            print(f'{where}: success {results[where][0]:.2f} from the task start after 20,000 steps, '
                  f'{20_000 / wall:,.0f} env steps/s of learning')
        assert results['ros'][0] >= 0.9 and results['ros'][0] == results['in-process'][0], results
    finally:
        for env in ros_envs:
            env.close()
