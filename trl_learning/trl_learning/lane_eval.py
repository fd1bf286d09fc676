"""Evaluation from the task start on all of a worker's environments at once (no rclpy).

A worker with E lanes (a3c.envs_per_worker) evaluated on lane 0 alone: `episodes` episodes one after another,
while its other lanes stood still. On a long task that is most of the worker's time (maze40: 10 failing episodes
of 1,600 steps every 25,000 env steps, one environment stepped at a time). Here the episodes run side by side on
the E environments, with one forward pass for all of them per step and every lane's step sent before any answer
is awaited (the BatchedWorker's way of acting), until `episodes` episodes have ended. The rules are
task_start_eval.evaluate_policy's: task start only (reset_to(None)), actions sampled from the policy as in
training, nothing learned, success = terminated with a positive task return, progress asked at each episode's
end. Every episode started is run to its end, so the ones that finish first are not favoured.
"""
from typing import Callable, List, Optional, Sequence

import numpy as np
import torch

from trl_learning import networks
from trl_learning.networks import encode_observations


def _send(env, action: int) -> None:
    if hasattr(env, 'step_async'):
        env.step_async(action)


def _receive(env, action: int):
    return env.step_wait() if hasattr(env, 'step_async') else env.step(action)


def evaluate_lanes(envs: Sequence, model, encoding: str, episodes: int,
                   should_stop: Optional[Callable[[], bool]] = None,
                   progress: Optional[Sequence[Optional[Callable[[], Optional[float]]]]] = None) -> dict:
    """`episodes` episodes from the task start spread over `envs` (at most one per environment at a time).
    Returns what evaluate_policy returns; when should_stop() says so, the episodes that ended (fewer than
    `episodes`: the caller drops such a cut evaluation)."""
    if episodes < 1:
        raise ValueError(f'evaluate_lanes: episodes = {episodes}: must be >= 1')
    if not envs:
        raise ValueError('evaluate_lanes: no environments')
    device = next(model.parameters()).device
    started, ended = 0, []  # ended: (success, steps, progress or None) per finished episode
    lanes = {}  # env index -> [observation, (h, c), task return, steps]

    def begin(i: int) -> None:
        nonlocal started
        started += 1
        lanes[i] = [envs[i].reset_to(None), tuple(s.to(device) for s in model.initial_state()), 0.0, 0]

    for i in range(min(len(envs), episodes)):
        begin(i)
    with torch.no_grad():
        while lanes:
            if should_stop is not None and should_stop():
                break
            ids = list(lanes)
            x = torch.from_numpy(encode_observations([lanes[i][0] for i in ids], encoding)).to(device)
            h = torch.cat([lanes[i][1][0] for i in ids])
            c = torch.cat([lanes[i][1][1] for i in ids])
            logits, _, (h, c) = model(x, (h, c))
            actions = networks.sample_actions(logits).tolist()
            for k, i in enumerate(ids):
                lanes[i][1] = (h[k:k + 1], c[k:k + 1])
                _send(envs[i], int(actions[k]))
            steps = [_receive(envs[i], int(actions[k])) for k, i in enumerate(ids)]
            for i, step in zip(ids, steps):
                lane = lanes[i]
                lane[0], lane[3] = step.observation, lane[3] + 1
                lane[2] += float(step.reward_terms.get('task', step.reward))
                if not (step.terminated or step.truncated):
                    continue
                success = bool(step.terminated and lane[2] > 0)
                ask = progress[i] if progress is not None else None
                value = ask() if ask is not None else None
                ended.append((success, lane[3], None if value is None else (1.0 if success else float(value))))
                del lanes[i]
                if started < episodes:
                    begin(i)
    run = len(ended)
    got: List[float] = [p for _, _, p in ended if p is not None]
    return {'episodes': run, 'successes': sum(s for s, _, _ in ended), 'success_rate': sum(s for s, _, _ in ended)
            / max(1, run), 'mean_steps': sum(n for _, n, _ in ended) / max(1, run),
            'mean_progress': float(np.mean(got)) if got else float('nan')}
