"""trl/<task>-v0 with Stable-Baselines3 (a test dependency): SB3's own env checker passes, its CnnPolicy builds
and trains on a MuJoCo task's HxWx3 images, and PPO with an MlpPolicy learns maze7, the maze `trl train maze7`
runs, in a short run (success from the task start measured before and after, side by side)."""
import gymnasium
import numpy as np
import pytest

import trl_tools.gym_envs  # noqa: F401 (registers trl/<task>-v0)
from helpers.gym_success import success_rate


@pytest.fixture(autouse=True)
def _sb3_logs_in_tmp_path(tmp_path, monkeypatch):
    """SB3's learn() makes a log folder even when it logs nothing: $SB3_LOGDIR, else a new /tmp/SB3-<date>."""
    monkeypatch.setenv('SB3_LOGDIR', str(tmp_path / 'sb3'))


@pytest.mark.parametrize('name', ['maze7', 'conveyance', 'grasp'])
def test_sb3s_env_checker_passes(name):
    from stable_baselines3.common.env_checker import check_env
    check_env(gymnasium.make(f'trl/{name}-v0').unwrapped, warn=False)


def test_cnn_policy_builds_and_trains_on_camera_images():
    from stable_baselines3 import PPO
    env = gymnasium.make('trl/conveyance-v0', max_episode_steps=32)
    model = PPO('CnnPolicy', env, n_steps=32, batch_size=32, n_epochs=1, seed=0, verbose=0)
    model.learn(64)
    # SB3 took the HxWx3 uint8 observations for an image and transposed them to channel-first for its CNN
    assert model.policy.observation_space.shape == (3, 64, 64) and model.num_timesteps >= 64


@pytest.mark.timeout(300)
def test_ppo_with_an_mlp_policy_learns_maze7():
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    torch.set_num_threads(1)
    model = PPO('MlpPolicy', make_vec_env('trl/maze7-v0', n_envs=4, seed=0), n_steps=256, batch_size=256,
                learning_rate=1e-3, ent_coef=0.01, seed=0, verbose=0)
    before = success_rate(model)
    model.learn(20_000)
    after = success_rate(model)
    assert after >= 0.9 and after > before, (before, after)  # measured here (2026-12-25): 0.06 before, 1.00 after


@pytest.mark.slow  # 20,000 PPO steps (~15 s); the MLP policy's run above stays in the fast tier
def test_the_stock_cnn_policy_refuses_the_maze_and_small_view_cnn_learns_it():
    """SB3's NatureCNN needs 36 x 36 images; trl_tools.sb3_extractors.SmallViewCNN (App. D's maze convolutions on
    the one-hot cell codes) makes CnnPolicy train on trl/maze7-v0's 9 x 9 window, channel-last or transposed."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from trl_tools.sb3_extractors import SmallViewCNN, policy_kwargs
    torch.set_num_threads(1)
    with pytest.raises((AssertionError, ValueError, RuntimeError)):
        PPO('CnnPolicy', gymnasium.make('trl/maze7-v0'))
    space = gymnasium.make('trl/maze7-v0').observation_space
    extractor = SmallViewCNN(space)
    obs = torch.as_tensor(np.stack([space.sample() for _ in range(3)]), dtype=torch.float32)
    transposed = SmallViewCNN(gymnasium.spaces.Box(0, 4, (1, 9, 9), np.uint8))
    transposed.load_state_dict(extractor.state_dict())
    assert torch.allclose(extractor(obs), transposed(obs.permute(0, 3, 1, 2)))  # the same features either way
    model = PPO('CnnPolicy', make_vec_env('trl/maze7-v0', n_envs=4, seed=0), n_steps=256, batch_size=256,
                learning_rate=1e-3, ent_coef=0.01, seed=0, verbose=0, policy_kwargs=policy_kwargs())
    before = success_rate(model)
    model.learn(20_000)
    after = success_rate(model)
    assert after >= 0.9 and after > before, (before, after)
