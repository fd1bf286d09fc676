"""Which phase's data and updates the tendency node takes (no rclpy): it trusts only the curriculum.

The curriculum node publishes its phase (PhaseStatus, transient local); the tendency node follows it:
- `~/submit`: episodes of the phase the curriculum is in, or, while it builds the next phase ('extending'),
  of that next phase (its tickets carry i + 1, see curriculum_service); never of a phase already trained, being
  trained, or further ahead. One phase is held at a time.
- `~/train` (an action goal): only the curriculum's phase, and only with data held for it. A refused goal
  does not mark the phase trained.
- Crash consistency: curriculum.json is written after the tendency update of a phase, so after a kill the
  tendency model can be at most one phase ahead of the curriculum. When the curriculum (resumed) trains a phase
  that the model has already been updated on, `on_status` answers 'rollback': the node restores the weights
  from before that update (tendency.pt keeps them), so the phase is redone with hints of the right age, as an
  uninterrupted run would have had them.
Standalone (no curriculum given): any phase after the trained one is taken, as a single-user tool would expect.
"""
import dataclasses
from typing import Optional


@dataclasses.dataclass
class PhaseGate:
    trained_phase: int = 0              # the model has been updated on phases 1 .. trained_phase
    follow_curriculum: bool = True
    curriculum_phase: Optional[int] = None   # the latest PhaseStatus phase_index (None: not heard yet)
    curriculum_state: str = ''
    held_phase: Optional[int] = None    # the phase whose episodes are held
    training_phase: Optional[int] = None     # the phase being trained right now

    def on_status(self, phase: int, state: str) -> Optional[str]:
        """A PhaseStatus arrived. Returns 'rollback' when the curriculum trains a phase the model was already
        updated on (it resumed from an older checkpoint); the caller restores the previous weights and then
        calls rolled_back()."""
        self.curriculum_phase, self.curriculum_state = int(phase), str(state)
        if self.follow_curriculum and state == 'training' and 1 <= phase <= self.trained_phase \
                and self.training_phase is None:
            return 'rollback'
        return None

    def rolled_back(self, to_phase: int) -> None:
        self.trained_phase = int(to_phase)
        self.held_phase = None

    def _allowed(self) -> str:
        if not self.follow_curriculum:
            return f'phases after {self.trained_phase}'
        c = self.curriculum_phase
        return f'phase {c}' + (f' or {c + 1}' if self.curriculum_state == 'extending' else '')

    def check_submit(self, phase: int) -> None:
        """ValueError unless episodes of `phase` may be stored now."""
        if phase < 1:
            raise ValueError(f'phase_index {phase}: phases are 1-based')
        if phase <= self.trained_phase or phase == self.training_phase:
            raise ValueError(f'stale: episodes of phase {phase}, the classifier was already trained on phase '
                             f'{self.training_phase or self.trained_phase}')
        if self.follow_curriculum:
            c = self.curriculum_phase
            if c is None:
                raise ValueError('no phase status from the curriculum yet: episodes are taken for its phase only')
            if not (phase == c or (phase == c + 1 and self.curriculum_state == 'extending')):
                raise ValueError(f'episodes of phase {phase}: the curriculum is in phase {c} '
                                 f'({self.curriculum_state}); taken: {self._allowed()}')
        if self.held_phase is not None and phase != self.held_phase:
            raise ValueError(f'episodes of phase {phase}; the held data is of phase {self.held_phase}: train it '
                             f'first (one phase at a time)')

    def stored(self, phase: int) -> None:
        self.held_phase = int(phase)

    def check_train(self, phase: int, held: int) -> None:
        """ValueError unless `phase` may be trained now on `held` observations."""
        if phase < 1:
            raise ValueError(f'phase_index {phase}: phases are 1-based')
        if self.training_phase is not None:
            raise ValueError(f'phase {self.training_phase} is being trained')
        if phase <= self.trained_phase:
            raise ValueError(f'phase_index {phase}: stale, phase {self.trained_phase} was trained already')
        if self.follow_curriculum and phase != self.curriculum_phase:
            raise ValueError(f'phase_index {phase}: the curriculum is in phase {self.curriculum_phase}')
        if not held or self.held_phase != phase:
            raise ValueError(f'nothing to train on for phase {phase}: no episodes of it were submitted'
                             + (f' (held: phase {self.held_phase})' if self.held_phase is not None and held else ''))

    def begin_training(self, phase: int) -> None:
        self.training_phase, self.held_phase = int(phase), None

    def end_training(self, trained: bool) -> None:
        """trained: the update is in (the phase counts as trained); False: cancelled or failed."""
        if trained:
            self.trained_phase = self.training_phase
        self.training_phase = None
