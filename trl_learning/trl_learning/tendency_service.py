"""What the tendency node decides, without ROS: the classifier's hints, the episodes it takes (PhaseGate's rules),
one update at a time from the held data (fitted on a copy while hints still come from the old weights, then
installed), the repeated goal answered with its first result, the rollback to the weights from before the last
update when a resumed curriculum redoes that phase, and tendency.pt (atomic; it keeps those earlier weights).

Thread-safe: the node serves hints, submissions and the update in callback groups of their own.
"""
import dataclasses
import pathlib
import threading
from typing import Callable, List, Optional, Tuple

import numpy as np
import torch

from trl_learning.checkpoint import atomic_torch_save
from trl_learning.tendency import TendencyClassifier, UpdateCancelled, hint_from_probability
from trl_learning.tendency_phases import PhaseGate


@dataclasses.dataclass
class UpdateResult:
    outcome: str          # 'succeeded', 'aborted' (refused: nothing trained) or 'canceled' (the data is kept)
    message: str = ''
    loss: float = 0.0
    accuracy: float = 0.0
    samples: int = 0      # observations the update trained on
    held: int = 0         # observations held for the phase

    @property
    def success(self) -> bool:
        return self.outcome == 'succeeded'


class TendencyService:
    def __init__(self, classifier: TendencyClassifier, hint_mapping: str, model_path: Optional[pathlib.Path],
                 follow_curriculum: bool, logger):
        self.classifier, self.hint_mapping, self.model_path, self.log = classifier, hint_mapping, model_path, logger
        self.gate = PhaseGate(follow_curriculum=follow_curriculum)
        self.previous = None  # (phase, classifier state) from before the last update: what a rollback restores
        self.results = {}     # phase -> UpdateResult of its update (a repeated goal gets it again)
        self.lock = threading.Lock()        # the gate, the held data, the weights, the file
        self.train_lock = threading.Lock()  # one update at a time
        # told of every change of the weights (loaded, updated, rolled back), under the lock: the engines publish
        # them to the policy workers, which hint from them (trl_learning.tendency_hints)
        self.on_weights: Optional[Callable[[], None]] = None

    def load(self) -> None:
        """tendency.pt, when there is one; ValueError naming the file when it cannot be read."""
        if self.model_path is None or not self.model_path.is_file():
            return
        try:
            payload = torch.load(self.model_path, weights_only=True)
            self.classifier.load_state_dict(payload)
            self.gate.trained_phase = int(payload.get('trained_phase', 0))
            if payload.get('previous') is not None:
                self.previous = (int(payload['previous_phase']), payload['previous'])
        except Exception as exc:
            raise ValueError(f'{self.model_path}: cannot load the tendency model: {exc}') from exc
        self.log.info(f'loaded {self.model_path} ({self.classifier.updates} updates, trained through phase '
                      f'{self.gate.trained_phase})')
        self._weights_changed()

    def hints(self, batch: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """(P(success), hints) of a checked batch: one forward pass with one set of weights, old or new; zero
        hints before the first update (Alg. 1: phase 1 has no tendency)."""
        trained = self.classifier.trained  # read before the forward pass: new weights never give untrained hints
        probs = self.classifier.probabilities(batch)
        return probs, (hint_from_probability(probs, self.hint_mapping) if trained else np.zeros_like(probs))

    def submit(self, phase: int, episodes: List[Tuple[np.ndarray, bool]]) -> int:
        """Hold labelled episodes of `phase` (all checked batches) if the gate takes them; returns how many
        observations are held now. ValueError (nothing stored) when the gate refuses the phase."""
        with self.lock:
            self.gate.check_submit(phase)
            for batch, success in episodes:
                self.classifier.add_episode(batch, bool(success))
            self.gate.stored(phase)
            return self.classifier.held_observations

    def on_status(self, phase: int, state: str) -> None:
        """The curriculum's PhaseStatus: roll back when it redoes a phase the model was updated on already."""
        with self.lock:
            if self.gate.on_status(phase, state) != 'rollback':
                return
            if self.previous is None or self.previous[0] != phase - 1:
                self.log.error(f'the curriculum trains phase {phase} again, but the model was updated through '
                               f'phase {self.gate.trained_phase} and keeps no weights from before phase {phase}: '
                               f'going on with the newer weights')
                self.gate.rolled_back(phase - 1)
                return
            self.classifier.load_state_dict(self.previous[1])
            self.gate.rolled_back(phase - 1)
            self.previous = None
            self.results = {p: r for p, r in self.results.items() if p < phase}
            self._save()
            self._weights_changed()
            self.log.warning(f'the curriculum resumed before phase {phase}: rolled the model back to its weights '
                             f'after phase {phase - 1}, so phase {phase} is redone as in an uninterrupted run')

    def train(self, phase: int, on_epoch: Optional[Callable[[int, int, float], bool]] = None) -> UpdateResult:
        """Update on the data held for `phase`. `on_epoch(epoch, epochs, loss)` returning False cancels (the data
        is then held again, unless new data came meanwhile). A phase trained already gets its first result."""
        with self.train_lock:
            with self.lock:
                if phase in self.results:  # a goal sent again (its first answer was lost): the same result
                    return self.results[phase]
                try:
                    self.gate.check_train(phase, self.classifier.held_observations)
                except ValueError as exc:
                    return UpdateResult('aborted', str(exc))
                data = self.classifier.take_data()
                self.gate.begin_training(phase)
            try:
                net, report = self.classifier.fit(data, on_epoch)
            except UpdateCancelled as exc:
                with self.lock:
                    self.gate.end_training(False)
                    if not self.classifier.held_observations:
                        self.classifier.restore_data(data)
                        self.gate.stored(phase)
                return UpdateResult('canceled', str(exc))
            except Exception:
                with self.lock:
                    self.gate.end_training(False)
                raise
            with self.lock:
                self.previous = (self.gate.trained_phase, self.classifier.state_dict())
                self.classifier.install(net)
                self.gate.end_training(True)
                self._save()
                self._weights_changed()
                result = UpdateResult('succeeded', f'phase {phase}: {report.samples} of {report.held} observations',
                                      report.loss, report.accuracy, report.samples, report.held)
                self.results = {phase: result}
            return result

    def _weights_changed(self) -> None:
        if self.on_weights is not None:
            self.on_weights()

    def _save(self) -> None:
        if self.model_path is not None:
            payload = dict(self.classifier.state_dict(), trained_phase=self.gate.trained_phase)
            if self.previous is not None:
                payload.update(previous=self.previous[1], previous_phase=self.previous[0])
            atomic_torch_save(payload, self.model_path)
