"""Tendency hints computed where the reward is (no rclpy): a copy of the classifier in each policy worker, fed the
weights the tendency service publishes after every update, so a worker asks no service for them. Both engines use
it: the embedded engine's weights come through shared memory (trl_learning.local_links), the node suite's on the
tendency node's latched ~/weights topic (trl_learning.ros.workers).

`HintModel` gives the hints TendencyService.hints (and so ~/evaluate) gives for the same weights and frames: the
frames laid out by the tendency node's own ClassifierInputs, one forward pass, zero hints before the first update.
`weights_payload` / `read_payload`: the weights as bytes for the topic (torch.save of the network's state_dict
with what the copy needs to lay out its frames; read back with torch.load(weights_only=True)).
"""
import io
from typing import Optional, Sequence

import numpy as np
import torch

from trl_learning.tendency import TendencyClassifier
from trl_learning.tendency_inputs import ClassifierInputs


class HintModel:
    """Hints from a copy of the classifier; `load` installs published weights (until then every hint is 0)."""

    def __init__(self, obs_shape: Sequence[int], encoding: str, observation_encoding: str, hint_mapping: str):
        self.inputs = ClassifierInputs(obs_shape, encoding, observation_encoding, max_frames=1 << 62)
        self.classifier = TendencyClassifier(self.inputs.net_shape, hint_mapping)

    def load(self, net_state: dict, trained: bool) -> None:
        with torch.no_grad():
            for mine, theirs in zip(self.classifier.net.state_dict().values(), net_state.values()):
                mine.copy_(theirs)
        self.classifier.trained = bool(trained)

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        return self.classifier.hints(self.classifier.check_batch(self.inputs.arrays(observations)))


def weights_payload(classifier: TendencyClassifier, obs_shape: Sequence[int], encoding: str,
                    observation_encoding: str, trained_phase: int) -> bytes:
    """What the tendency node publishes on ~/weights: the network's weights and how to lay out its frames."""
    buffer = io.BytesIO()
    torch.save({'net': classifier.net.state_dict(), 'trained': classifier.trained, 'updates': classifier.updates,
                'trained_phase': int(trained_phase), 'hint_mapping': classifier.hint_mapping,
                'obs_shape': [int(s) for s in obs_shape], 'encoding': encoding,
                'observation_encoding': observation_encoding}, buffer)
    return buffer.getvalue()


def read_payload(data: bytes) -> dict:
    """The payload of weights_payload; ValueError for bytes that are not one."""
    try:
        payload = torch.load(io.BytesIO(bytes(data)), weights_only=True)
        missing = {'net', 'trained', 'hint_mapping', 'obs_shape', 'encoding', 'observation_encoding'} - set(payload)
    except Exception as exc:
        raise ValueError(f'tendency weights: not a weights payload ({type(exc).__name__}: {exc})') from exc
    if missing:
        raise ValueError(f'tendency weights: the payload lacks {sorted(missing)}')
    return payload


class PublishedHints:
    """hint_fn over published payloads: `offer(data)` takes a new one (the latest wins), the call hints from the
    last one taken; 0 until the first. The model is built from the first payload (its shapes and encodings).

    A payload that is not one, or whose network does not fit the model built from the first, is refused: the
    weights in use stay, `refused` counts it and `last_refusal` says why (anyone may publish on a topic)."""

    def __init__(self):
        self.model: Optional[HintModel] = None
        self._pending: Optional[bytes] = None
        self.refused, self.last_refusal = 0, ''

    def offer(self, data: bytes) -> None:
        self._pending = bytes(data)

    def _take(self, data: bytes) -> None:
        try:
            payload = read_payload(data)
            model = self.model or HintModel(payload['obs_shape'], payload['encoding'],
                                            payload['observation_encoding'], payload['hint_mapping'])
            shapes = [tuple(t.shape) for t in model.classifier.net.state_dict().values()]
            given = payload['net']
            if not isinstance(given, dict) or [tuple(getattr(t, 'shape', ())) for t in given.values()] != shapes:
                raise ValueError('tendency weights: the network does not fit the classifier (its layers differ)')
            model.load(given, payload['trained'])
        except (ValueError, TypeError, KeyError) as exc:
            self.refused, self.last_refusal = self.refused + 1, str(exc)[:300]
            return
        self.model = model

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        if self._pending is not None:
            data, self._pending = self._pending, None
            self._take(data)
        if self.model is None:
            return np.zeros(len(observations))
        return self.model(observations)
