"""n-step returns and GAE for A3C rollouts, with `terminated` and `truncated` kept apart.

For a rollout of T steps, step t has reward r_t, value V_t = V(s_t), and `next_values[t]` = V(s_{t+1}), the value
of the observation that step t produced (for a truncated step, the value of its final observation).

- terminated[t]: s_{t+1} is terminal; nothing follows it, so it is worth 0 (no bootstrap).
- truncated[t]: the time limit cut the episode; s_{t+1} is not terminal, bootstrap from next_values[t].
- otherwise the rollout continues with step t+1 (its last step bootstraps from next_values[T-1]).

Return:   R_t = r_t + gamma * (0 if terminated[t] else (next_values[t] if truncated[t] or t = T-1 else R_{t+1}))
GAE:      delta_t = r_t + gamma * (1 - terminated[t]) * next_values[t] - V_t
          A_t = delta_t + gamma * lambda * (0 if terminated[t] or truncated[t] else A_{t+1})
With lambda = 1 the GAE targets A_t + V_t equal the n-step returns (tested).
"""
import numpy as np


def _check(rewards, values, next_values, terminated, truncated):
    arrays = [np.asarray(a, dtype=np.float64) for a in (rewards, values, next_values)]
    flags = [np.asarray(a, dtype=bool) for a in (terminated, truncated)]
    n = len(arrays[0])
    if any(len(a) != n for a in arrays + flags):
        raise ValueError('returns: rewards, values, next_values, terminated, truncated must have one length')
    if np.any(flags[0] & flags[1]):
        raise ValueError('returns: a step cannot be both terminated and truncated')
    return arrays + flags


def n_step_returns(rewards, values, next_values, terminated, truncated, gamma: float) -> np.ndarray:
    r, _, nv, term, trunc = _check(rewards, values, next_values, terminated, truncated)
    out = np.zeros_like(r)
    running = 0.0
    for t in reversed(range(len(r))):
        if term[t]:
            following = 0.0
        elif trunc[t] or t == len(r) - 1:
            following = nv[t]
        else:
            following = running
        running = r[t] + gamma * following
        out[t] = running
    return out


def gae(rewards, values, next_values, terminated, truncated, gamma: float, lam: float) -> np.ndarray:
    r, v, nv, term, trunc = _check(rewards, values, next_values, terminated, truncated)
    adv = np.zeros_like(r)
    running = 0.0
    for t in reversed(range(len(r))):
        delta = r[t] + gamma * (0.0 if term[t] else nv[t]) - v[t]
        if term[t] or trunc[t]:
            running = 0.0
        running = delta + gamma * lam * running
        adv[t] = running
    return adv
