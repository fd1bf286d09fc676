"""The tendency classifier T(O) of Tendency RL (paper Sec. 4.1): P(the state leads to success | O).

Labelling (the paper: "trains on both success and failure trajectories"; our exact rule): every observation of
an episode that reached the goal is a positive example (1), every observation of one that did not is a negative
example (0). Class imbalance: each class gets half of the loss weight (sample weight 0.5 / class frequency), so
a phase with 5 % successes still teaches the positive class. Loss: logistic (binary cross-entropy on logits).

No history (Sec. 1, 4.1): `update()` trains from the previous weights on the data of the current phase only and
then drops that data; only the weights carry what earlier phases taught.

Bounded updates (our choice; the paper gives no size): the phase's data is held as a uniform random sample of at
most `max_observations` observations (reservoir sampling over everything added), so an update costs at most
epochs x max_observations sample passes and the held data a fixed amount of memory, however long a phase runs.
An update can also run beside hinting: `take_data()` hands the phase's data out, `fit()` trains a copy of the
network (with a per-epoch callback that may cancel), `install()` swaps the new weights in.

Hint: T(O) = 2 p - 1 ('centered', in [-1, 1], positive iff p > 0.5) or sign(2 p - 1) ('sign'), see
TRLConfig.hint_mapping. Before the first update the hint is 0: the paper trains phase 1 with the environment's
reward alone (Alg. 1).
"""
import copy
import dataclasses
from typing import Callable, Optional, Sequence, Tuple

import numpy as np
import torch
from torch import nn

from trl_learning.trl_config import HINT_MAPPINGS


def _as_float(obs: np.ndarray) -> np.ndarray:
    arr = np.asarray(obs)
    out = arr.astype(np.float32)
    return out / 255.0 if arr.dtype == np.uint8 else out


class TendencyNet(nn.Module):
    """A small CNN for images (H, W) or (C, H, W), an MLP for vectors (n,). Outputs one logit."""

    def __init__(self, obs_shape: Tuple[int, ...]):
        super().__init__()
        self.obs_shape = tuple(int(s) for s in obs_shape)
        if len(self.obs_shape) == 1:
            self.body = nn.Sequential(nn.Linear(self.obs_shape[0], 64), nn.ReLU(), nn.Linear(64, 64), nn.ReLU())
            features = 64
        elif len(self.obs_shape) in (2, 3):
            channels = 1 if len(self.obs_shape) == 2 else self.obs_shape[0]
            self.body = nn.Sequential(
                nn.Conv2d(channels, 16, 3, padding=1), nn.ReLU(),
                nn.Conv2d(16, 32, 3, stride=2, padding=1), nn.ReLU(),
                nn.AdaptiveAvgPool2d(4), nn.Flatten(), nn.Linear(32 * 16, 64), nn.ReLU())
            features = 64
        else:
            raise ValueError(f'TendencyNet: observation shape {obs_shape} is neither a vector nor an image')
        self.head = nn.Linear(features, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if len(self.obs_shape) == 2:
            x = x.unsqueeze(1)
        return self.head(self.body(x)).squeeze(-1)


@dataclasses.dataclass
class UpdateReport:
    loss: float
    accuracy: float
    samples: int
    positives: int
    held: int = 0             # observations the phase produced (samples is at most max_observations of them)


@dataclasses.dataclass
class PhaseData:
    """One phase's labelled observations, handed out for training (uniformly subsampled to the cap)."""

    x: np.ndarray             # float observations
    y: np.ndarray             # 1.0 success, 0.0 failure
    held: int                 # observations seen in the phase


class UpdateCancelled(Exception):
    """fit() stopped because its per-epoch callback asked it to."""


MAX_OBSERVATIONS = 4096
"""Default cap on the observations one update trains on (see the module docstring): 4,096 x 20 epochs of a 9 x 9
Maze view take ~30 s on one loaded core here; the paper gives no size."""


class TendencyClassifier:
    """Holds the current phase's labelled observations until `update()`, then only the weights."""

    def __init__(self, obs_shape: Sequence[int], hint_mapping: str = 'centered', learning_rate: float = 1e-3,
                 epochs: int = 20, batch_size: int = 256, seed: int = 0, max_observations: int = MAX_OBSERVATIONS):
        if hint_mapping not in HINT_MAPPINGS:
            raise ValueError(f'hint_mapping {hint_mapping!r}: must be one of {HINT_MAPPINGS}')
        if epochs < 1 or batch_size < 1 or not learning_rate > 0:
            raise ValueError(f'epochs ({epochs}) and batch_size ({batch_size}) must be >= 1, '
                             f'learning_rate ({learning_rate}) > 0')
        if max_observations < 1:
            raise ValueError(f'max_observations ({max_observations}) must be >= 1')
        self.max_observations = int(max_observations)
        self._sampler = np.random.default_rng(seed)  # the reservoir's draws
        self.obs_shape = tuple(int(s) for s in obs_shape)
        self.hint_mapping, self.learning_rate, self.epochs, self.batch_size = \
            hint_mapping, learning_rate, epochs, batch_size
        self._generator = torch.Generator().manual_seed(seed)
        with torch.random.fork_rng():
            torch.manual_seed(seed)
            self.net = TendencyNet(self.obs_shape)
        self.trained = False
        self.updates = 0
        self._clear()

    def _clear(self) -> None:
        self._x = self._y = None  # the reservoir, allocated at the first episode
        self._filled = self._seen = 0

    # ---------------------------------------------------------------------------------------- data
    def check_batch(self, observations) -> np.ndarray:
        arr = np.asarray(observations)
        if arr.ndim != len(self.obs_shape) + 1 or tuple(arr.shape[1:]) != self.obs_shape:
            raise ValueError(f'tendency: observations of shape {tuple(arr.shape[1:])} (batch {arr.shape[:1]}), '
                             f'the classifier takes {self.obs_shape}')
        if not np.isfinite(arr.astype(np.float64)).all():
            raise ValueError('tendency: observations hold NaN or inf')
        return arr

    def add_episode(self, observations, success: bool) -> None:
        """Store one episode of the current phase, labelled by its outcome (into the reservoir: once it holds
        max_observations, the n-th observation seen replaces a random one with probability max / n)."""
        arr = _as_float(self.check_batch(observations))
        if self._x is None:
            self._x = np.empty((self.max_observations,) + self.obs_shape, dtype=np.float32)
            self._y = np.empty(self.max_observations, dtype=np.float32)
        label = 1.0 if success else 0.0
        for obs in arr:
            self._seen += 1
            if self._filled < self.max_observations:
                slot = self._filled
                self._filled += 1
            else:
                slot = int(self._sampler.integers(self._seen))
                if slot >= self.max_observations:
                    continue
            self._x[slot], self._y[slot] = obs, label

    @property
    def held_observations(self) -> int:
        """Observations held for the next update (at most max_observations)."""
        return int(self._filled)

    @property
    def seen_observations(self) -> int:
        """Observations added since the last update (all of them, held or not)."""
        return int(self._seen)

    def take_data(self) -> PhaseData:
        """Hand the phase's data out and drop it here (ValueError when there is none)."""
        if not self._filled:
            raise ValueError('tendency: no labelled episodes to train on in this phase')
        data = PhaseData(self._x[:self._filled].copy(), self._y[:self._filled].copy(), self._seen)
        self._clear()
        return data

    def restore_data(self, data: PhaseData) -> None:
        """Give taken data back (an update that was cancelled): the phase is as it was."""
        self._clear()
        self._x = np.empty((self.max_observations,) + self.obs_shape, dtype=np.float32)
        self._y = np.empty(self.max_observations, dtype=np.float32)
        n = min(len(data.y), self.max_observations)
        self._x[:n], self._y[:n] = data.x[:n], data.y[:n]
        self._filled, self._seen = n, data.held

    # -------------------------------------------------------------------------------------- update
    def update(self) -> UpdateReport:
        """Train on the held data from the current weights, then drop the data."""
        data = self.take_data()  # dropped before training: nothing of the phase outlives this call
        net, report = self.fit(data)
        self.install(net)
        return report

    def fit(self, data: PhaseData, on_epoch: Optional[Callable[[int, int, float], bool]] = None):
        """Train a copy of the current network on `data`; returns (network, report) without touching the
        classifier (hints go on from the old weights meanwhile). `on_epoch(epoch, epochs, mean loss)` after every
        epoch; when it returns False, UpdateCancelled is raised."""
        x, y = torch.from_numpy(data.x), torch.from_numpy(data.y)
        net = copy.deepcopy(self.net)
        positives = int(y.sum().item())
        counts = {1.0: positives, 0.0: len(y) - positives}
        weights = torch.where(y > 0.5, 0.5 / max(counts[1.0], 1), 0.5 / max(counts[0.0], 1)) * len(y)
        optimiser = torch.optim.Adam(net.parameters(), lr=self.learning_rate)
        loss_fn = nn.BCEWithLogitsLoss(reduction='none')
        net.train()
        for epoch in range(self.epochs):
            order = torch.randperm(len(y), generator=self._generator)
            total = 0.0
            for start in range(0, len(y), self.batch_size):
                idx = order[start:start + self.batch_size]
                loss = (loss_fn(net(x[idx]), y[idx]) * weights[idx]).mean()
                optimiser.zero_grad()
                loss.backward()
                optimiser.step()
                total += loss.item() * len(idx)
            if on_epoch is not None and on_epoch(epoch + 1, self.epochs, total / len(y)) is False:
                raise UpdateCancelled(f'update cancelled after epoch {epoch + 1} of {self.epochs}')
        net.eval()
        with torch.no_grad():
            logits = net(x)
            loss = float((loss_fn(logits, y) * weights).mean())
            accuracy = float(((logits > 0).float() == y).float().mean())
        return net, UpdateReport(loss=loss, accuracy=accuracy, samples=len(y), positives=positives, held=data.held)

    def install(self, net: 'TendencyNet') -> None:
        """Make a network from fit() the classifier's (one reference swap: a hint sees old or new weights)."""
        self.net = net
        self.trained = True
        self.updates += 1

    # -------------------------------------------------------------------------------------- output
    def probabilities(self, observations) -> np.ndarray:
        arr = self.check_batch(observations)
        with torch.no_grad():
            return torch.sigmoid(self.net(torch.from_numpy(_as_float(arr)))).numpy().astype(np.float64)

    def hints(self, observations) -> np.ndarray:
        """T(O) for a batch (0 before the first update)."""
        probs = self.probabilities(observations)
        if not self.trained:
            return np.zeros_like(probs)
        return hint_from_probability(probs, self.hint_mapping)

    def state_dict(self) -> dict:
        return {'obs_shape': list(self.obs_shape), 'hint_mapping': self.hint_mapping, 'trained': self.trained,
                'updates': self.updates, 'net': self.net.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        if tuple(state['obs_shape']) != self.obs_shape:
            raise ValueError(f'tendency: saved model takes observations {tuple(state["obs_shape"])}, '
                             f'this one {self.obs_shape}')
        self.net.load_state_dict(state['net'])
        self.trained, self.updates = bool(state['trained']), int(state['updates'])


def hint_from_probability(probs, mapping: str = 'centered') -> np.ndarray:
    centered = 2.0 * np.asarray(probs, dtype=np.float64) - 1.0
    if mapping == 'centered':
        return centered
    if mapping == 'sign':
        return np.where(centered > 0, 1.0, -1.0)
    raise ValueError(f'hint mapping {mapping!r}: must be one of {HINT_MAPPINGS}')
