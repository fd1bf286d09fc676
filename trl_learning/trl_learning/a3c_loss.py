"""The A3C loss (Mnih et al. 2016) of one or more rollouts, computed in one batched replay through the network.

Each rollout (trl_learning.a3c.Rollout) is up to t_max steps of one episode of one environment (a lane). They are
replayed together: padded to the longest, (T, E, ...) through ActorCritic.forward_lanes, and every sum below
runs over a mask of the real steps. The loss is the sum of the lanes' own A3C losses, each exactly the paper's
per-worker loss: policy gradient with the n-step (or GAE) advantage, critic squared error, entropy bonus.
A rollout whose `learning` is 'gains' (start_tickets.LEARNINGS) enters the policy gradient only at its steps of
positive advantage, and the entropy bonus not at all; the critic learns from every step ('actor_gains': from
none). With A3CConfig.normalize_advantage the policy gradient's advantages are normalised over the update's
steps first (then the gains rule applies).
Returns and advantages come from trl_learning.returns, per lane (they are short numpy loops).
"""
import math
from typing import Optional, Sequence

import numpy as np
import torch

from trl_learning.returns import gae, n_step_returns


def lanes_loss(model, rollouts: Sequence, rewards: Sequence[np.ndarray], config,
               terms: Optional[dict] = None, entropy_coef: Optional[float] = None) -> torch.Tensor:
    """Sum of the A3C losses of `rollouts` (each with its shaped `rewards`), replayed through `model`. `terms`: a
    dict to fill with the update's policy_loss, value_loss and entropy per step and the entropy_coef used (plain
    floats, for logs). `entropy_coef`: the bonus's coefficient (None: config.entropy_coef; EntropyCoefficient)."""
    beta = config.entropy_coef if entropy_coef is None else float(entropy_coef)
    lengths = [len(r.actions) for r in rollouts]
    steps, lanes = max(lengths), len(rollouts)
    x = torch.zeros((steps, lanes) + tuple(model.input_shape))
    actions = torch.zeros((steps, lanes), dtype=torch.long)
    for k, r in enumerate(rollouts):
        x[:lengths[k], k] = torch.cat(r.inputs)
        actions[:lengths[k], k] = torch.as_tensor(r.actions)
    h0 = torch.cat([r.initial_state[0] for r in rollouts])
    c0 = torch.cat([r.initial_state[1] for r in rollouts])
    logits, values, _ = model.forward_lanes(x.to(h0.device), (h0, c0))
    log_p = torch.log_softmax(logits, dim=-1)
    log_probs = log_p.gather(-1, actions.to(h0.device).unsqueeze(-1)).squeeze(-1)
    entropy = -(log_p.exp() * log_p).sum(-1)
    v_all = values.detach().cpu().numpy().astype(np.float64)
    returns, advantages = np.zeros((steps, lanes)), np.zeros((steps, lanes))
    mask = np.zeros((steps, lanes), bool)
    for k, (r, rw) in enumerate(zip(rollouts, rewards)):
        n = lengths[k]
        v = v_all[:n, k]
        next_values = np.append(v[1:], r.bootstrap)
        terminated, truncated = np.zeros(n, bool), np.zeros(n, bool)
        terminated[-1], truncated[-1] = r.terminated, r.truncated
        returns[:n, k] = n_step_returns(rw, v, next_values, terminated, truncated, config.gamma)
        if config.gae_lambda < 1.0:
            advantages[:n, k] = gae(rw, v, next_values, terminated, truncated, config.gamma, config.gae_lambda)
        else:
            advantages[:n, k] = returns[:n, k] - v
        mask[:n, k] = True

    def tensor(a):
        return torch.as_tensor(a, dtype=torch.float32, device=h0.device)
    if config.normalize_advantage and mask.sum() > 1:
        real = advantages[mask]
        advantages = np.where(mask, (advantages - real.mean()) / (real.std() + 1e-8), 0.0)
    gains = np.array([r.learning in ('gains', 'actor_gains') for r in rollouts])
    no_critic = np.array([r.learning == 'actor_gains' for r in rollouts])
    policy_advantages = np.where(gains[None, :], np.maximum(advantages, 0.0), advantages)
    m = tensor(mask)
    policy_loss = -(log_probs * tensor(policy_advantages) * m).sum()
    value_loss = 0.5 * (((tensor(returns) - values) ** 2) * tensor(mask & ~no_critic[None, :])).sum()
    entropy_sum = (entropy * tensor(mask & ~gains[None, :])).sum()
    if terms is not None:  # the logged entropy is the policy's at every step, in the bonus or not
        n = float(mask.sum())
        terms.update(policy_loss=float(policy_loss.detach()) / n, value_loss=float(value_loss.detach()) / n,
                     entropy=float((entropy * m).sum().detach()) / n, entropy_coef=beta)
    return policy_loss + config.value_loss_coef * value_loss - beta * entropy_sum


class EntropyCoefficient:
    """The entropy bonus's coefficient a worker uses: A3CConfig.entropy_coef, fixed; with entropy_target > 0
    adapted after every update towards the target (SAC's automatic temperature, Haarnoja et al. 2018, as a
    multiplicative step on its log): beta <- beta * exp(rate * (target - the update's mean entropy)), kept in
    [MIN, MAX]. A policy flatter than the target lowers it (no pull towards the uniform policy), a sharper one
    raises it."""

    MIN, MAX = 1e-6, 1.0

    def __init__(self, config):
        self.target, self.rate = config.entropy_target, config.entropy_adapt_rate
        self.value = float(config.entropy_coef)
        if self.target > 0:
            self.value = min(self.MAX, max(self.MIN, self.value))

    def after_update(self, terms: dict) -> None:
        """`terms`: lanes_loss's, with the update's mean entropy per step."""
        if self.target > 0 and 'entropy' in terms:
            step = self.rate * (self.target - terms['entropy'])
            self.value = min(self.MAX, max(self.MIN, self.value * math.exp(step)))
