"""The success rate of a Gymnasium-trained model (SB3's predict) from the task start of trl/maze7-v0."""


def success_rate(model, episodes: int = 50) -> float:
    """`episodes` episodes of trl/maze7-v0, reset with seeds 0.. (actions sampled, as in training)."""
    import gymnasium
    import trl_tools.gym_envs  # noqa: F401 (registers trl/<task>-v0)
    env = gymnasium.make('trl/maze7-v0')
    wins = 0
    for i in range(episodes):
        obs, _ = env.reset(seed=i)
        while True:
            action, _ = model.predict(obs, deterministic=False)
            obs, reward, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                wins += reward > 0
                break
    return wins / episodes
