"""A features extractor for SB3's CnnPolicy on the small views of trl's tasks (a maze's 9 x 9 window), which
SB3's NatureCNN refuses (its 8 x 8 / 4, 4 x 4 / 2, 3 x 3 convolutions need 36 x 36 pixels):

    from trl_tools.sb3_extractors import SmallViewCNN, policy_kwargs
    PPO('CnnPolicy', gymnasium.make('trl/maze7-v0'), policy_kwargs=policy_kwargs())

SmallViewCNN is paper App. D's maze convolutions (12 4x4, 24 3x3, 48 2x2 filters, stride 1, ReLU; no LSTM: SB3's
policies are feedforward) and a linear layer to `features_dim`. A maze's cell codes (uint8 0..4) are one-hot
encoded as the TRL learner sees them (trl_learning.networks.encode_observation); any other image is scaled as
SB3 scales images (uint8 / 255). It takes channel-last (H, W, C) observations, as trl/<task>-v0 gives them, or
channel-first ones (SB3's VecTransposeImage). stable-baselines3 is not a dependency of trl-ros: install it to
use this module (the tests do).
"""
import gymnasium
import numpy as np
import torch
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

MAZE_CODES = 5  # free, wall, exit, agent, outside (trl_learning.networks.MAZE_CODES)
CONVS = ((12, 4), (24, 3), (48, 2))  # paper App. D, the maze network


class SmallViewCNN(BaseFeaturesExtractor):
    def __init__(self, observation_space: gymnasium.spaces.Box, features_dim: int = 96):
        shape = observation_space.shape
        if len(shape) != 3:
            raise ValueError(f'SmallViewCNN: observations of shape {shape}; it takes images (H, W, C) or (C, H, W)')
        super().__init__(observation_space, features_dim)
        # channel-last unless the first axis is the small one (SB3's transposed images)
        self.channel_last = shape[-1] <= shape[0]
        h, w, c = shape if self.channel_last else (shape[1], shape[2], shape[0])
        self.maze_codes = observation_space.dtype == np.uint8 and int(np.max(observation_space.high)) == MAZE_CODES - 1
        channels = MAZE_CODES if self.maze_codes else c
        layers = []
        for filters, size in CONVS:
            if h - size + 1 < 1 or w - size + 1 < 1:
                raise ValueError(f'SmallViewCNN: a {h} x {w} view is too small for the {size} x {size} convolution')
            layers += [nn.Conv2d(channels, filters, size), nn.ReLU()]
            channels, h, w = filters, h - size + 1, w - size + 1
        self.convs = nn.Sequential(*layers, nn.Flatten())
        self.linear = nn.Sequential(nn.Linear(channels * h * w, features_dim), nn.ReLU())

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        x = observations.permute(0, 3, 1, 2) if self.channel_last else observations
        if self.maze_codes:  # (B, 1, H, W) codes -> (B, 5, H, W) one-hot
            codes = x[:, 0].round().long().clamp(0, MAZE_CODES - 1)
            x = nn.functional.one_hot(codes, MAZE_CODES).permute(0, 3, 1, 2).float()
        elif self.observation_space.dtype == np.uint8:
            x = x.float() / 255.0
        return self.linear(self.convs(x))


def policy_kwargs(features_dim: int = 96) -> dict:
    """CnnPolicy's policy_kwargs with SmallViewCNN: SB3's own image scaling off (the extractor scales itself)."""
    return {'features_extractor_class': SmallViewCNN, 'features_extractor_kwargs': {'features_dim': features_dim},
            'normalize_images': False}
