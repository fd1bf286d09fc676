"""Curiosity-driven exploration (Pathak et al. 2017, "Curiosity-driven exploration by self-supervised
prediction"): the Intrinsic Curiosity Module on the A3C learner, the baseline of the paper's Table 2.

ICM learns a feature space phi(s) in which it predicts the action from two states (inverse model
g(phi(s), phi(s')) -> a) and the next features from a state and an action (forward model f(phi(s), a) ->
phi(s')). Its intrinsic reward for a transition is the forward model's error there,

    r_i = eta / 2 ||f(phi(s_t), a_t) - phi(s_{t+1})||^2,

added to the task reward r_f. Features that the inverse model needs are those the agent's actions change, so
what the agent cannot affect does not draw it. It is trained with the policy, from the same rollouts:

    loss = A3C loss + loss_scale * sum_t [(1 - beta) L_I + beta L_F],   L_I = cross entropy of g's action,
                                                                        L_F = 1/2 ||f - phi(s')||^2

Constants are ICM's (pathak22/noreward-rl constants.py): eta = 0.01 (PREDICTION_BETA), beta = 0.2
(FORWARD_LOSS_WT), loss_scale = 10 (PREDICTION_LR_SCALE; the paper's lambda = 0.1 on the policy loss,
put on the other side). Their losses are batch means multiplied by the batch of 20; ours are sums over the
rollout's steps, as the A3C loss here is. Their forward loss is 0.5 * mean over features * 288, which is our
0.5 * sum over features for their 288 features; with 512 (Mario's 4 x 4 x 32) ours weighs 512 / 288 of theirs.
Their code can clip r_f + r_i to [-1, 1] (REWARD_CLIP); not here (r_f is 0 or 1 and r_i small). The encoder is
ICM's "universe head" (3 x 3 convolutions of 32 filters, stride 2, ELU), as many as bring the input to 4 x 4
or less and at most 4 (ICM's 4 on its 42 x 42 input; 2 for the maze's 9 x 9 view; an input over 64 pixels
keeps a larger map), then 256-unit hidden layers in g and f, as ICM's. The ICM's gradients are clipped apart
from the policy's (as ICM does), with the same max_grad_norm.

The module lives inside the policy network (ActorCritic.icm), so the Hogwild sharing, the shared Adam, the
workers' pulls and the checkpoint carry it with the policy; acting and evaluating never use it.
"""
import dataclasses
from typing import List, Optional, Sequence

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F


@dataclasses.dataclass(frozen=True)
class CuriosityConstants:
    eta: float = 0.01         # intrinsic reward scale (ICM's PREDICTION_BETA)
    beta: float = 0.2         # forward loss weight against the inverse loss (FORWARD_LOSS_WT)
    loss_scale: float = 10.0  # the ICM loss's weight against the policy's (PREDICTION_LR_SCALE = 1 / lambda)


class ICM(nn.Module):
    def __init__(self, input_shape: Sequence[int], num_actions: int, filters: int = 32, hidden: int = 256):
        super().__init__()
        channels, h, w = (int(s) for s in input_shape)
        layers = []
        while not layers or (max(h, w) > 4 and len(layers) < 2 * 4):  # <= 4 stride-2 convolutions (+ ELU each)
            layers += [nn.Conv2d(channels, filters, 3, stride=2, padding=1), nn.ELU()]
            channels, h, w = filters, (h + 1) // 2, (w + 1) // 2
        self.encoder = nn.Sequential(*layers, nn.Flatten())
        self.feature_size = filters * h * w
        self.num_actions = num_actions
        self.inverse = nn.Sequential(nn.Linear(2 * self.feature_size, hidden), nn.ReLU(),
                                     nn.Linear(hidden, num_actions))
        self.forward_model = nn.Sequential(nn.Linear(self.feature_size + num_actions, hidden), nn.ReLU(),
                                           nn.Linear(hidden, self.feature_size))

    def forward(self, x: torch.Tensor, next_x: torch.Tensor, actions: torch.Tensor):
        """A batch of transitions: the inverse model's action logits, the forward model's prediction of
        phi(s'), and phi(s') itself."""
        phi, next_phi = self.encoder(x), self.encoder(next_x)
        logits = self.inverse(torch.cat([phi, next_phi], dim=1))
        one_hot = F.one_hot(actions, self.num_actions).to(phi.dtype)
        predicted = self.forward_model(torch.cat([phi, one_hot], dim=1))
        return logits, predicted, next_phi


def _transitions(rollouts, device):
    x = torch.cat([torch.cat(r.inputs) for r in rollouts]).to(device)
    next_x = torch.cat([torch.cat(r.next_inputs) for r in rollouts]).to(device)
    actions = torch.as_tensor([a for r in rollouts for a in r.actions], dtype=torch.long, device=device)
    return x, next_x, actions


def intrinsic_rewards(icm: ICM, rollouts, constants: CuriosityConstants) -> List[np.ndarray]:
    """r_i of every step of every rollout (one batched pass, no gradient), a numpy array per rollout."""
    device = next(icm.parameters()).device
    with torch.no_grad():
        _, predicted, next_phi = icm(*_transitions(rollouts, device))
        error = 0.5 * ((predicted - next_phi) ** 2).sum(dim=1)
    r_i = (constants.eta * error).cpu().numpy().astype(np.float64)
    return np.split(r_i, np.cumsum([len(r.actions) for r in rollouts])[:-1])


def icm_loss(icm: ICM, rollouts, constants: CuriosityConstants, terms: Optional[dict] = None) -> torch.Tensor:
    """loss_scale * sum over the rollouts' steps of (1 - beta) L_I + beta L_F; `terms` gets the per-step
    inverse and forward losses (plain floats, for logs)."""
    device = next(icm.parameters()).device
    x, next_x, actions = _transitions(rollouts, device)
    logits, predicted, next_phi = icm(x, next_x, actions)
    inverse = F.cross_entropy(logits, actions, reduction='sum')
    forward = 0.5 * ((predicted - next_phi) ** 2).sum()
    if terms is not None:
        n = float(len(actions))
        terms.update(icm_inverse_loss=float(inverse.detach()) / n, icm_forward_loss=float(forward.detach()) / n)
    return constants.loss_scale * ((1.0 - constants.beta) * inverse + constants.beta * forward)
