"""The policy networks of paper App. D: convolutions (stride 1), an LSTM, a fully connected layer, and actor and
critic heads. ReLU after every convolution and after the FC layer (the paper does not name the activation;
ReLU is what A3C used, Mnih et al. 2016).

| preset          | convolutions (filters @ size)          | LSTM | FC  |
| maze            | 12@4x4, 24@3x3, 48@2x2                 | 384  | 96  |
| mario           | 48@4x4, 48@3x3, 96@2x2                 | 960  | 240 |
| mujoco          | 12@4x4, 24@3x3, 48@2x2, 48@2x2         | 1536 | 96  |
| pick_and_place  | mujoco + 96@2x2                        | 480  | 96  |

Pooling (our choice; App. D names none): the MuJoCo presets put a 2 x 2 max-pool (ceil mode) after each of their
first three convolutions. Taken literally, four stride-1 convolutions on a 64 x 64 image leave 48 x 57 x 57 =
155,952 features, and an LSTM of 1536 units on them has 958 M input weights (3.8 GB): no machine trains that in
A3C. With the pools: 48 x 6 x 6 = 1,728 features (64 x 64) and 96 x 1 x 17 (160 x 32). Maze and Mario inputs are
small (9 x 9, 16 x 13) and stay exactly as the paper gives them.

Inputs are float tensors (batch, channels, height, width). `encode_observation` turns a task's raw observation
into that: Maze codes (uint8 0..4) become 5 one-hot channels, rgb8 images are scaled to [0, 1] channels-first,
depth (H, W) float gets one channel.
"""
import dataclasses
from typing import Dict, Optional, Sequence, Tuple

import numpy as np
import torch
from torch import nn


@dataclasses.dataclass(frozen=True)
class NetworkSpec:
    convs: Tuple[Tuple[int, int], ...]   # (filters, kernel size), stride 1
    lstm: int
    fc: int
    pool_after: int = 0                  # the first `pool_after` convolutions are followed by a 2 x 2 max-pool


PRESETS: Dict[str, NetworkSpec] = {
    'maze': NetworkSpec(((12, 4), (24, 3), (48, 2)), 384, 96),
    'mario': NetworkSpec(((48, 4), (48, 3), (96, 2)), 960, 240),
    'mujoco': NetworkSpec(((12, 4), (24, 3), (48, 2), (48, 2)), 1536, 96, pool_after=3),
    'pick_and_place': NetworkSpec(((12, 4), (24, 3), (48, 2), (48, 2), (96, 2)), 480, 96, pool_after=3),
}

MAZE_CODES = 5  # free, wall, exit, agent, outside


def encode_observation(obs: np.ndarray, encoding: str) -> np.ndarray:
    """Raw observation -> float32 (C, H, W)."""
    arr = np.asarray(obs)
    if encoding == 'maze_codes':
        if arr.ndim != 2:
            raise ValueError(f'maze observation of shape {arr.shape}: expected (H, W) codes')
        return (np.arange(MAZE_CODES)[:, None, None] == arr[None]).astype(np.float32)
    if encoding == 'mono8':  # a grey camera image: one channel in [0, 1]
        if arr.ndim != 2:
            raise ValueError(f'mono8 observation of shape {arr.shape}: expected (H, W)')
        return arr[None].astype(np.float32) / 255.0
    if encoding == 'rgb8':
        if arr.ndim != 3 or arr.shape[2] != 3:
            raise ValueError(f'rgb8 observation of shape {arr.shape}: expected (H, W, 3)')
        return np.ascontiguousarray(arr.transpose(2, 0, 1), dtype=np.float32) / 255.0
    if encoding == 'depth':
        if arr.ndim != 2:
            raise ValueError(f'depth observation of shape {arr.shape}: expected (H, W)')
        return arr[None].astype(np.float32)
    raise ValueError(f'observation encoding {encoding!r}: one of maze_codes, mono8, rgb8, depth')


def encode_observations(observations, encoding: str) -> np.ndarray:
    """Raw observations (a list, or an array with a leading batch axis) -> float32 (N, C, H, W), in one
    vectorised pass (the batched worker encodes all its lanes' new frames at once)."""
    if len(observations) == 0:
        raise ValueError('encode_observations: no observations')
    arr = np.stack([np.asarray(o) for o in observations]) if isinstance(observations, (list, tuple)) \
        else np.asarray(observations)
    if encoding == 'maze_codes' and arr.ndim == 3:
        return (np.arange(MAZE_CODES)[None, :, None, None] == arr[:, None]).astype(np.float32)
    if encoding == 'rgb8' and arr.ndim == 4 and arr.shape[3] == 3:
        return np.ascontiguousarray(arr.transpose(0, 3, 1, 2), dtype=np.float32) / 255.0
    if encoding == 'mono8' and arr.ndim == 3:
        return arr[:, None].astype(np.float32) / 255.0
    if encoding == 'depth' and arr.ndim == 3:
        return arr[:, None].astype(np.float32)
    encode_observation(arr[0], encoding)  # the one-frame check names what is wrong
    raise ValueError(f'{encoding} observations of shape {arr.shape}: not a batch of frames')


class NormLSTMCell(nn.Module):
    """An LSTM cell with layer normalisation (Ba et al. 2016, Sec. 3.1): the input and the recurrent projections
    of the four gates normalised each, and the cell before its tanh; the gates' biases are the normalisations'.
    Our option (A3CConfig.lstm_layer_norm): the maze40 policies that broke had their LSTM's gates saturated (in
    three of four, 82-90 % of the output gates below 0.05 on every view: h ~ 0 whatever the agent sees), where no
    gradient moves them back (docs/results.md, 2026-12-25)."""

    def __init__(self, inputs: int, hidden: int):
        super().__init__()
        self.ih = nn.Linear(inputs, 4 * hidden, bias=False)
        self.hh = nn.Linear(hidden, 4 * hidden, bias=False)
        self.norm_ih, self.norm_hh = nn.LayerNorm(4 * hidden), nn.LayerNorm(4 * hidden)
        self.norm_c = nn.LayerNorm(hidden)
        nn.init.zeros_(self.norm_hh.bias)  # one bias a gate: the input normalisation's

    def step(self, projected_x: torch.Tensor, state: Tuple[torch.Tensor, torch.Tensor]):
        """One step from the input's projection already normalised (norm_ih(ih(x))): forward_lanes computes that
        for all steps at once."""
        h, c = state
        i, f, g, o = (projected_x + self.norm_hh(self.hh(h))).chunk(4, -1)
        c = torch.sigmoid(f) * c + torch.sigmoid(i) * torch.tanh(g)
        return torch.sigmoid(o) * torch.tanh(self.norm_c(c)), c

    def forward(self, x: torch.Tensor, state: Tuple[torch.Tensor, torch.Tensor]):
        return self.step(self.norm_ih(self.ih(x)), state)


class ActorCritic(nn.Module):
    def __init__(self, input_shape: Sequence[int], num_actions: int, spec: NetworkSpec, lstm_layer_norm: bool = False):
        super().__init__()
        self.input_shape = tuple(int(s) for s in input_shape)
        if len(self.input_shape) != 3:
            raise ValueError(f'ActorCritic: input shape {self.input_shape} must be (channels, height, width)')
        layers, channels = [], self.input_shape[0]
        h, w = self.input_shape[1:]
        for i, (filters, size) in enumerate(spec.convs):
            layers += [nn.Conv2d(channels, filters, size, stride=1), nn.ReLU()]
            channels, h, w = filters, h - size + 1, w - size + 1
            if h < 1 or w < 1:
                raise ValueError(f'ActorCritic: input {self.input_shape} is too small for convolutions {spec.convs}')
            if i < spec.pool_after:
                layers.append(nn.MaxPool2d(2, ceil_mode=True))
                h, w = -(-h // 2), -(-w // 2)
        self.convs = nn.Sequential(*layers, nn.Flatten())
        self.lstm = NormLSTMCell(channels * h * w, spec.lstm) if lstm_layer_norm else nn.LSTMCell(channels * h * w,
                                                                                                  spec.lstm)
        self.fc = nn.Sequential(nn.Linear(spec.lstm, spec.fc), nn.ReLU())
        self.actor = nn.Linear(spec.fc, num_actions)
        self.critic = nn.Linear(spec.fc, 1)
        self.spec, self.num_actions = spec, num_actions
        self.icm = None  # the curiosity module (trl_learning.curiosity), when the learner uses it
        # Small initial policy logits: a near-uniform first policy explores (as in common A3C implementations).
        nn.init.normal_(self.actor.weight, std=0.01)
        nn.init.zeros_(self.actor.bias)
        if not lstm_layer_norm:
            self.lstm.bias_ih.data.zero_()
            self.lstm.bias_hh.data.zero_()

    def initial_state(self, batch: int = 1) -> Tuple[torch.Tensor, torch.Tensor]:
        zeros = torch.zeros(batch, self.spec.lstm)
        return zeros, zeros.clone()

    def forward(self, x: torch.Tensor, state: Optional[Tuple[torch.Tensor, torch.Tensor]] = None):
        """x: (batch, C, H, W). Returns policy logits, values (batch,), and the next LSTM state."""
        if x.dim() != 4 or tuple(x.shape[1:]) != self.input_shape:
            raise ValueError(f'ActorCritic: observation batch of shape {tuple(x.shape)}, the network takes '
                             f'(batch, {", ".join(map(str, self.input_shape))})')
        if state is None:
            state = self.initial_state(x.shape[0])
        h, c = self.lstm(self.convs(x), state)
        features = self.fc(h)
        return self.actor(features), self.critic(features).squeeze(-1), (h, c)

    def forward_sequence(self, x: torch.Tensor, state: Tuple[torch.Tensor, torch.Tensor]):
        """One episode's steps x: (T, C, H, W) from LSTM state `state` (batch 1): forward_lanes with one lane.
        Same result as T forward calls (tested), much cheaper to backpropagate."""
        if x.dim() != 4 or tuple(x.shape[1:]) != self.input_shape:
            raise ValueError(f'ActorCritic: observation sequence of shape {tuple(x.shape)}, the network takes '
                             f'(T, {", ".join(map(str, self.input_shape))})')
        logits, values, state = self.forward_lanes(x.unsqueeze(1), state)
        return logits[:, 0], values[:, 0], state

    def forward_lanes(self, x: torch.Tensor, state: Tuple[torch.Tensor, torch.Tensor]):
        """E lanes' steps x: (T, E, C, H, W) from LSTM states `state` ((E, hidden) each): logits (T, E, A),
        values (T, E), the states after step T. The convolutions, the LSTM's input projection and the heads run
        as one batch of T * E (none of them is recurrent); only the hidden-to-hidden product steps through time,
        for all E at once, inside one torch.lstm call (no Python loop over steps). A lane shorter than T is
        padded; its outputs past its length are not to be used (the worker masks them), nor is its last state.
        Same result as T * E forward calls (tested)."""
        if x.dim() != 5 or tuple(x.shape[2:]) != self.input_shape:
            raise ValueError(f'ActorCritic: lane sequences of shape {tuple(x.shape)}, the network takes '
                             f'(T, E, {", ".join(map(str, self.input_shape))})')
        steps, lanes = x.shape[:2]
        features = self.convs(x.reshape(steps * lanes, *self.input_shape)).view(steps, lanes, -1)
        cell = self.lstm
        if isinstance(cell, NormLSTMCell):  # no fused kernel: the input projection batched, the steps in a loop
            projected, (h, c), outs = cell.norm_ih(cell.ih(features)), state, []
            for t in range(steps):
                h, c = cell.step(projected[t], (h, c))
                outs.append(h)
            out, h, c = torch.stack(outs), h.unsqueeze(0), c.unsqueeze(0)
        else:
            out, h, c = torch.lstm(features, (state[0].unsqueeze(0), state[1].unsqueeze(0)),
                                   [cell.weight_ih, cell.weight_hh, cell.bias_ih, cell.bias_hh],
                                   True, 1, 0.0, self.training, False, False)
        out = self.fc(out.reshape(steps * lanes, -1))
        return (self.actor(out).view(steps, lanes, -1), self.critic(out).view(steps, lanes),
                (h.squeeze(0), c.squeeze(0)))


def sample_actions(logits: torch.Tensor) -> torch.Tensor:
    """One action per row of logits, drawn from softmax(logits) (what Categorical(logits=).sample() does,
    without building a distribution object per step). The learner's workers and the evaluation both act through
    it, by attribute (networks.sample_actions), so one replacement reaches both (tests/test_engines_agree.py)."""
    return torch.multinomial(torch.softmax(logits, dim=-1), 1).squeeze(-1)


def build_network(preset: str, input_shape: Sequence[int], num_actions: int, curiosity: bool = False,
                  lstm_layer_norm: bool = False) -> ActorCritic:
    """`curiosity`: with ICM (trl_learning.curiosity) as its `icm` submodule, so that sharing, the optimizer and
    the checkpoint carry it along. `lstm_layer_norm`: NormLSTMCell in place of the LSTM cell."""
    if preset not in PRESETS:
        raise ValueError(f'network preset {preset!r}: one of {sorted(PRESETS)}')
    model = ActorCritic(input_shape, num_actions, PRESETS[preset], lstm_layer_norm)
    if curiosity:
        from trl_learning.curiosity import ICM
        model.icm = ICM(input_shape, num_actions)
    return model
