"""What the tendency classifier takes, from the frames of an ~/evaluate or ~/submit request (no rclpy).

Each frame is checked (its image encoding is the node's, it decodes, its shape is obs_shape, Maze codes are
0..4) and laid out for the classifier: (H, W, 3) -> (3, H, W); Maze codes -> 5 one-hot channels (scaled by 1/255
as grey levels, codes 0..4 would be near-zero inputs that a few updates cannot separate). Errors name the frame.
"""
from typing import Callable, Sequence, Tuple

import numpy as np

from trl_learning.networks import MAZE_CODES, encode_observation


class ClassifierInputs:
    def __init__(self, obs_shape: Sequence[int], encoding: str, observation_encoding: str, max_frames: int):
        self.obs_shape, self.encoding, self.max_frames = tuple(obs_shape), encoding, max_frames
        self.one_hot = observation_encoding == 'maze_codes'
        shape = self.obs_shape
        if self.one_hot:
            self.net_shape = (MAZE_CODES,) + shape
        else:
            self.net_shape = (shape[2], shape[0], shape[1]) if len(shape) == 3 else shape

    def check_count(self, frames: int) -> None:
        if frames > self.max_frames:
            raise ValueError(f'{frames} observations in one request: at most {self.max_frames} '
                             f'(max_request_observations)')

    def arrays(self, observations) -> np.ndarray:
        """`batch` of frames already decoded, in this node's own encoding (a worker's or the embedded engine's)."""
        return self.batch([(self.encoding, lambda o=o: o) for o in observations])

    def batch(self, frames: Sequence[Tuple[str, Callable[[], np.ndarray]]]) -> np.ndarray:
        """`frames`: (image encoding, decode() -> array) per observation. One array in the classifier's layout."""
        self.check_count(len(frames))
        images = []
        for i, (encoding, decode) in enumerate(frames):
            if encoding != self.encoding:
                raise ValueError(f'observation {i}: encoding {encoding[:80]!r}, this node takes {self.encoding!r}')
            try:
                img = decode()
            except ValueError as exc:
                raise ValueError(f'observation {i}: {exc}') from exc
            if tuple(img.shape) != self.obs_shape:
                raise ValueError(f'observation {i}: image of shape {tuple(img.shape)}, this node takes '
                                 f'{self.obs_shape}')
            if self.one_hot:
                if img.size and int(img.max()) >= MAZE_CODES:  # one-hot would make such cells all-zero inputs
                    raise ValueError(f'observation {i}: Maze code {int(img.max())}, codes are 0..{MAZE_CODES - 1}')
                img = encode_observation(img, 'maze_codes')
            elif img.ndim == 3:
                img = img.transpose(2, 0, 1)
            images.append(img)
        if not images:
            raise ValueError('no observations in the request')
        return np.stack(images)
