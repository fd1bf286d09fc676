"""The curriculum as a service: the blocking TRL loop (trl_loop.run_curriculum, in a thread of its own) meets
asynchronous policy workers that ask for start states and report how their episodes ended. No rclpy here:
curriculum_node only turns SampleStart / ReportOutcome requests into `sample()` / `report()` calls.

`CurriculumService` is the loop's Trainer (curriculum_api.Trainer):
- `train_phase(P_i)` publishes P_i and blocks until the MasteryTracker says the workers' latest outcomes from
  >= mastery_threshold of P_i succeeded ("latest" by ticket serial, that is by when the episode began), or
  after `phase_episode_budget` counted episodes. N_i = episodes counted in the phase.
- `success_rate(s, m)` (Alg. 2) hands the candidate s to the workers as the start of exactly m episodes (m
  tickets; meanwhile the other lanes get P_i's idle starts) and blocks until those m have been reported:
  SuccessRate comes from the policy's own rollouts. Our choice: those are ordinary A3C episodes (the policy learns
  from them too); the paper does not say that measuring must not train, and separate frozen rollouts would cost
  a second policy copy per worker. Why exactly m tickets: with the candidate open to every lane, the first m
  outcomes to *arrive* decided, and a success (tens of steps) arrives long before a failure (a whole episode,
  1,600 steps on maze40), so with 16 lanes nearly every candidate measured 1.0 ("too easy") whatever its true
  rate. A ticket not reported within `ticket_timeout_s` (a worker that died) is written off and one more is
  handed out, so the extension cannot hang; its late report is stale, no offence. With `candidate_max_steps`
  (not the paper's: 0, the default, leaves the task's limit) a candidate's tickets carry that step limit, so a
  failing measurement costs that many steps, not a whole episode (1,600 on maze40); a success that would have
  come later counts as a failure; `phase_max_steps` does the same for P_i's starts. `candidate_learning` (not
  the paper's either) sets their tickets' `learning` ('none': acted on and reported, learned nothing from;
  'gains': only their better-than-expected steps train the policy), and `candidate_lanes` bounds how many of a
  batch's tickets are out at once (the other lanes get P_i's idle starts).

Start ids: (generation << 32) | serial, one per ticket: every published start set (a phase, a candidate, the
idle set between phases) is a new generation, and every ticket of it a new serial. The service trusts only what
it issued: an outcome is counted once, for a ticket handed out from the set being counted; a start_id never
handed out, or reported a second time, is refused and counted in `refused_outcomes` (so made-up or replayed
reports cannot fake mastery); an outcome quoting an older generation is stale (workers finish episodes after the
set changed) and is refused without counting against anybody. Generations start at a random base, so tickets of
an earlier run of the node are not mistaken for this run's. Phase indices of tickets: P_i's
own starts carry i; every start handed out between two phases (candidates, idle starts while the curriculum
walks) carries i + 1, the phase being built, so the episodes they produce count as that phase's tendency data
(the classifier was already updated on phase i's).

Idle starts (our choice): while the loop is walking or updating the classifier the workers keep training on
P_i's starts rather than wait; those outcomes are acknowledged but not counted.

After the loop: `train_final(P_task)` trains from the task start until the last `final_window` outcomes from it
succeed >= mastery_threshold (one start state cannot use the per-start MasteryTracker), then `finish('done')`.
When done, workers keep getting task starts; when failed, `sample()` refuses with the loop's message.
"""
import collections
import dataclasses
import threading
import time
import random
from typing import Callable, Deque, Dict, List, Optional, Sequence, Set, Tuple

import numpy as np

from trl_learning.curriculum_api import MasteryTracker, PhaseTraining, State
from trl_learning.start_tickets import LEARNINGS, StartTicket

SLOT_BITS = 16      # at most 2^16 - 1 start states in a set
SERIAL_BITS = 32    # tickets per start set
STATES = ('waiting', 'training', 'extending', 'final', 'done', 'failed')


class CurriculumClosed(Exception):
    """The service was closed (node shutting down) while the loop waited for outcomes."""


@dataclasses.dataclass
class Status:
    state: str                # one of STATES
    phase_index: int          # i of the current (or last trained) phase P_i
    k: int                    # size of the current start set
    step_size: int            # x_i that made P_i
    iterations: int           # N_i so far (episodes counted in the phase)
    success_rate: float       # MasteryTracker success of P_i (or the final window's)
    keyframe_jumps: int
    keyframes_left: int
    message: str
    episodes_reported: int    # all outcomes acknowledged, counted or not
    refused_outcomes: int = 0  # reports of start_ids never handed out, or reported already


@dataclasses.dataclass
class _StartSet:
    generation: int
    phase_index: int
    states: List[State]
    kind: str                 # 'phase', 'candidate', 'final', 'task'
    tracker: Optional[MasteryTracker] = None
    outcomes: List[bool] = dataclasses.field(default_factory=list)
    window: Optional[Deque[bool]] = None
    next_slot: int = 0
    issued: Dict[int, int] = dataclasses.field(default_factory=dict)  # serial -> slot of tickets not yet reported
    # candidates': the slots still to hand out (m per candidate, then `overflow`, the idle set, is handed out),
    # each slot's outcomes, and when each ticket was issued
    pending: Optional[Deque[int]] = None
    overflow: Optional['_StartSet'] = None
    slot_outcomes: Dict[int, List[bool]] = dataclasses.field(default_factory=dict)
    issued_at: Dict[int, float] = dataclasses.field(default_factory=dict)
    written_off: Set[int] = dataclasses.field(default_factory=set)
    decided: Optional[Callable[[int, int], bool]] = None  # candidates': (successes, outcomes) -> verdict settled
    settled: Set[int] = dataclasses.field(default_factory=set)  # candidates whose verdict no more outcome changes


class CurriculumService:
    @classmethod
    def for_node(cls, mastery_threshold: float, config, on_change=None) -> 'CurriculumService':
        """The service of a curriculum_node config (curriculum_config.CurriculumNodeConfig): both engines' way."""
        return cls(mastery_threshold, config.phase_episode_budget, config.final_window, on_change=on_change,
                   ticket_timeout_s=config.candidate_ticket_timeout_s, candidate_max_steps=config.candidate_max_steps,
                   phase_max_steps=config.phase_max_steps, candidate_learning=config.candidate_learning,
                   candidate_lanes=config.candidate_lanes)

    def __init__(self, mastery_threshold: float, phase_episode_budget: int = 5000, final_window: int = 20,
                 on_change: Optional[Callable[[Status], None]] = None, first_generation: Optional[int] = None,
                 ticket_timeout_s: float = 600.0, clock: Callable[[], float] = time.monotonic,
                 candidate_max_steps: int = 0, candidate_learning: str = 'all', candidate_lanes: int = 0,
                 phase_max_steps: int = 0):
        if phase_episode_budget < 1:
            raise ValueError(f'phase_episode_budget = {phase_episode_budget}: must be >= 1')
        if final_window < 1:
            raise ValueError(f'final_window = {final_window}: must be >= 1')
        if not ticket_timeout_s > 0:
            raise ValueError(f'ticket_timeout_s = {ticket_timeout_s}: must be > 0')
        if not 0 <= candidate_max_steps < 1 << 32:
            raise ValueError(f'candidate_max_steps = {candidate_max_steps}: must be >= 0 (0: the task\'s limit) '
                             f'and <= 4294967295')
        if not 0 <= phase_max_steps < 1 << 32:
            raise ValueError(f'phase_max_steps = {phase_max_steps}: must be >= 0 (0: the task\'s limit) and '
                             f'<= 4294967295')
        self.candidate_max_steps, self.phase_max_steps = int(candidate_max_steps), int(phase_max_steps)
        if candidate_learning not in LEARNINGS:
            raise ValueError(f'candidate_learning = {candidate_learning!r}: one of {", ".join(LEARNINGS)}')
        if candidate_lanes < 0:
            raise ValueError(f'candidate_lanes = {candidate_lanes}: must be >= 0 (0: no bound)')
        self.candidate_learning, self.candidate_lanes = candidate_learning, int(candidate_lanes)
        self.ticket_timeout_s, self._clock = float(ticket_timeout_s), clock
        self.mastery_threshold = mastery_threshold
        self.phase_episode_budget = phase_episode_budget
        self.final_window = final_window
        self.on_change = on_change
        self._cv = threading.Condition()
        # a random base: a ticket of an earlier run of the node (a worker that outlived it) is unknown here
        self._generation = (random.randrange(1, 1 << 20) << 8) if first_generation is None else first_generation - 1
        self._handed: Dict[int, int] = {}  # generation -> tickets handed out
        self._set_of: Dict[int, Tuple[str, int]] = {}  # generation -> (kind, phase_index) of its set
        self._env_steps: Dict[Tuple[int, str], int] = {}  # (phase_index, 'training' | 'measuring') -> env steps
        self._refused = 0
        self._active: Optional[_StartSet] = None   # what sample() hands out
        self._counted: Optional[_StartSet] = None  # what report() counts (None while idle)
        self._state, self._message = 'waiting', 'waiting for the first phase'
        self._phase_index, self._step_size, self._next_step_size, self._closed = 0, 0, 0, False
        self._keyframe_jumps = self._keyframes_left = 0
        self._reported = 0
        self._candidates = 0  # candidates measured (success_rate) since the last phase ended
        self._phase_set: Optional[_StartSet] = None  # the last P_i published (status while extending)

    # ------------------------------------------------------------------ worker side (service callbacks)
    def sample(self, worker_id: str = '') -> StartTicket:
        """The next start state, round-robin over the published set (so every start of a phase gets tried).
        ValueError while there is nothing to hand out (no phase yet, or the curriculum failed)."""
        with self._cv:
            s = self._active
            if s is None:
                raise ValueError(f'no start state: the curriculum is {self._state} ({self._message})')
            if s.pending is not None and (not s.pending or 0 < self.candidate_lanes <= len(s.issued)):
                s = s.overflow  # the candidates' tickets are out (or as many as may be): the rest train on P_i
            if s.pending is not None:
                slot = s.pending.popleft()
            else:
                slot = s.next_slot % len(s.states)
                s.next_slot += 1
            serial = self._handed[s.generation]
            if serial >= 1 << SERIAL_BITS:
                raise ValueError(f'start set {s.generation}: {serial} tickets, no more ids')
            self._handed[s.generation] = serial + 1
            s.issued[serial] = slot
            if s.pending is not None:
                s.issued_at[serial] = self._clock()
            # max_steps: a candidate's (candidate_max_steps) and P_i's (phase_max_steps; its idle starts too),
            # 0 = the task's limit; learning: set on a candidate's tickets only (candidate_learning)
            candidate = s.kind == 'candidate'
            limit = self.candidate_max_steps if candidate else self.phase_max_steps if s.kind in ('phase', 'idle') \
                else 0
            return StartTicket((s.generation << SERIAL_BITS) | serial, s.states[slot], s.phase_index, limit,
                               self.candidate_learning if candidate else 'all')

    def report(self, start_id: int, phase_index: int, success: bool, steps: int = 0) -> bool:
        """Count one outcome. Returns True when it completed what the loop waited for (the phase advanced).
        ValueError for a start_id never handed out or reported already (counted in refused_outcomes), and for a
        stale one (nothing is counted then)."""
        refused = self._refused
        try:
            completed = self._report(start_id, phase_index, success, steps)
        except ValueError:
            if self._refused != refused:
                self._changed()  # the status counts refused reports as they come
            raise
        self._changed()
        return completed

    def _report(self, start_id: int, phase_index: int, success: bool, steps: int = 0) -> bool:
        generation, serial = start_id >> SERIAL_BITS, start_id & ((1 << SERIAL_BITS) - 1)
        with self._cv:
            if serial >= self._handed.get(generation, 0):
                self._refuse(f'start_id {start_id}: never handed out')
            self._reported += 1
            s = self._counted
            if s is None or generation != s.generation:
                self._account(generation, steps)  # an episode that ran all the same: its steps were spent
                raise ValueError(f'start_id {start_id}: stale (its start set was replaced); not counted')
            if phase_index != s.phase_index:
                self._refuse(f'start_id {start_id}: phase_index {phase_index}, the start was handed out in phase '
                             f'{s.phase_index}')
            if serial in s.written_off:
                s.written_off.discard(serial)
                self._account(generation, steps)
                raise ValueError(f'start_id {start_id}: reported after {self.ticket_timeout_s:g} s, written off '
                                 f'and replaced; not counted')
            slot = s.issued.pop(serial, None)
            if slot is None:
                self._refuse(f'start_id {start_id}: reported already; counted once')
            s.issued_at.pop(serial, None)
            self._account(generation, steps)
            completed = self._count(s, slot, bool(success), serial)
            self._cv.notify_all()
        return completed

    def _account(self, generation: int, steps: int) -> None:
        """Add a reported episode's env steps to its ticket's phase: 'measuring' for a candidate's (Alg. 2's
        SuccessRate), 'training' for every other (P_i's own, idle starts between phases, the task start)."""
        kind, phase = self._set_of.get(generation, ('idle', self._phase_index))
        key = (phase, 'measuring' if kind == 'candidate' else 'training')
        self._env_steps[key] = self._env_steps.get(key, 0) + max(0, int(steps))

    def env_steps(self, phase_index: int) -> Tuple[int, int]:
        """(training, measuring): env steps of the reported episodes whose tickets carried `phase_index`: P_i's
        own, and the extension that built P_i (its candidates' SuccessRate episodes, and the idle starts
        trained meanwhile). Summed over every phase: all reported env steps (those of episodes still running, or
        never reported, are not in it). A report is taken at its word: its ticket must have been handed out,
        and a replay of a counted ticket is refused while its set is counted, but a replayed report of a set that
        has moved on (stale) adds its steps again, and the steps a report says are not checked: the accounting
        trusts the workers (the node suite's ReplyCache absorbs their retries), the mastery does not."""
        with self._cv:
            return (self._env_steps.get((phase_index, 'training'), 0),
                    self._env_steps.get((phase_index, 'measuring'), 0))

    def _refuse(self, message: str) -> None:
        self._refused += 1
        self._cv.notify_all()  # the status changed
        raise ValueError(message)

    def _count(self, s: _StartSet, slot: int, success: bool, serial: int) -> bool:
        s.outcomes.append(success)
        if s.kind == 'phase':
            s.tracker.report(slot, success, order=serial)  # serials are handed out in order: when it began
            return s.tracker.mastered or len(s.outcomes) >= self.phase_episode_budget
        if s.kind in ('final', 'task'):
            s.window.append(success)
            return s.kind == 'final' and self._window_mastered(s)
        got = s.slot_outcomes.setdefault(slot, [])
        got.append(success)
        if s.decided is not None and slot not in s.settled and s.decided(sum(got), len(got)):
            s.settled.add(slot)  # its verdict is settled: its tickets not yet out are not handed out
            if s.pending is not None:
                s.pending = collections.deque(j for j in s.pending if j != slot)
        return False  # candidates: the loop counts their m outcomes each (or until settled)

    def _window_mastered(self, s: _StartSet) -> bool:
        return len(s.window) == self.final_window and float(np.mean(s.window)) >= self.mastery_threshold

    # ------------------------------------------------------------------ loop side (curriculum_api.Trainer)
    def _publish(self, states: Sequence[State], kind: str, phase_index: int, counted: bool = True) -> _StartSet:
        if not len(states):
            raise ValueError('an empty start set')
        if len(states) >= 1 << SLOT_BITS:
            raise ValueError(f'{len(states)} start states: at most {(1 << SLOT_BITS) - 1}')
        s = self._new_set(list(states), kind, phase_index)
        if kind == 'phase':
            s.tracker = MasteryTracker(len(states), self.mastery_threshold)
        if kind in ('final', 'task'):
            s.window = collections.deque(maxlen=self.final_window)
        self._active = s
        self._counted = s if counted else None
        return s

    def _new_set(self, states: List[State], kind: str, phase_index: int) -> _StartSet:
        self._generation += 1
        self._handed[self._generation] = 0
        self._set_of[self._generation] = (kind, phase_index)
        return _StartSet(self._generation, phase_index, states, kind)

    def _wait(self, done: Callable[[], bool]) -> None:
        while not done():
            if self._closed:
                raise CurriculumClosed('the curriculum service was closed')
            self._cv.wait(timeout=0.5)

    def resume_at(self, phases_done: int, current: Sequence[State] = (), candidates: int = 0) -> None:
        """A resumed curriculum: the next phase is phases_done + 1. `current` (P_i of the resume point, empty
        for a finished curriculum): the loop goes on with P_i's extension, so the workers train on P_i between
        the candidates' rollouts (uncounted), as they did before the stop, and the status says 'extending'.
        `candidates`: those the saved extension had measured (the status counts on from them)."""
        with self._cv:
            self._phase_index = int(phases_done)
            if len(current):
                self._phase_set = self._new_set(list(current), 'idle', self._phase_index + 1)
                self._active, self._counted = self._phase_set, None
                self._state, self._candidates = 'extending', int(candidates)
                self._message = f'resumed after phase {self._phase_index}' + (
                    f', its extension at {self._candidates} candidates' if candidates else '')
        self._changed()

    def announce(self, step_size: int, keyframe_jumps: int, keyframes_left: int) -> None:
        """What the next train_phase is made of (run_curriculum's on_phase_start), for the status."""
        with self._cv:
            self._next_step_size = step_size
            self._keyframe_jumps, self._keyframes_left = keyframe_jumps, keyframes_left

    def train_phase(self, start_states: Sequence[State], hint_fn=None,
                    mastery_threshold: float = None) -> PhaseTraining:
        """Blocks until P_i is mastered or its episode budget is spent. `hint_fn` is unused: in the node suite
        the workers fetch hints from the tendency node themselves."""
        if mastery_threshold is not None and mastery_threshold != self.mastery_threshold:
            raise ValueError(f'mastery_threshold {mastery_threshold} != the service\'s {self.mastery_threshold}')
        with self._cv:
            self._phase_index += 1
            self._state, self._message, self._step_size = 'training', '', self._next_step_size
            self._next_step_size = 0
            s = self._publish(start_states, 'phase', self._phase_index)
            self._phase_set = s
        self._changed()
        with self._cv:
            self._wait(lambda: s.tracker.mastered or len(s.outcomes) >= self.phase_episode_budget)
            mastered = s.tracker.mastered
            self._to_idle(s)
        self._changed()
        return PhaseTraining(iterations=len(s.outcomes), mastered=mastered, episodes=[],
                             episodes_held_remotely=len(s.outcomes))

    def _to_idle(self, s: _StartSet) -> None:
        """Between phases: keep the workers busy on the last set (not counted), tickets of the next phase."""
        self._state, self._candidates = 'extending', 0
        idle = self._new_set(s.states, 'idle', self._phase_index + 1)
        idle.next_slot = s.next_slot
        self._active, self._counted = idle, None

    def success_rate(self, state: State, rollouts: int) -> float:
        return self.success_rates([state], rollouts)[0]

    def success_rates(self, states: Sequence[State], rollouts: int,
                      decided: Optional[Callable[[int, int], bool]] = None) -> List[float]:
        """SuccessRate of each candidate, measured side by side: exactly `rollouts` tickets each, handed out
        interleaved (candidate 0, 1, .., 0, 1, ..) to whichever lanes ask, P_i's idle starts to the rest; blocks
        until all have been reported (TRLConfig.candidate_batch says why more than one). `decided(successes,
        outcomes)`: True once a candidate's verdict is settled (TRLConfig.candidate_stop); its tickets not yet out
        are then not handed out, its rate is the mean of the outcomes counted, and the wait does not wait for its
        tickets still out."""
        if rollouts < 1:
            raise ValueError(f'rollouts = {rollouts}: must be >= 1')
        if not len(states):
            raise ValueError('success_rates: no candidates')
        with self._cv:
            previous = self._active
            s = self._publish(list(states), 'candidate', self._phase_index + 1)
            s.decided = decided
            if previous is not None:  # m tickets each, then P_i's idle starts
                s.pending = collections.deque(j for _ in range(rollouts) for j in range(len(states)))
                s.overflow = previous
            # else (no phase yet): round robin, as many tickets as asked; the first m outcomes of each count
            self._wait(lambda: self._write_off_lost(s) or all(
                j in s.settled or len(s.slot_outcomes.get(j, ())) >= rollouts for j in range(len(states))))
            rates = [float(np.mean(s.slot_outcomes[j][:rollouts])) for j in range(len(states))]
            self._active, self._counted = previous, None  # back to idle starts
            # what an extension has done so far, for the status (an extension of a long task runs for minutes)
            self._candidates += len(states)
            key = self._phase_index + 1  # the phase being built: its candidates' and idle starts' tickets
            training, measuring = (self._env_steps.get((key, k), 0) for k in ('training', 'measuring'))
            self._message = (f'extending P_{self._phase_index}: {self._candidates} candidate'
                             f'{"s" if self._candidates != 1 else ""} measured, the last SuccessRate {rates[-1]:.2f}; '
                             f'env steps measuring {measuring:,}, training {training:,}')
        self._changed()
        return rates

    def _write_off_lost(self, s: _StartSet) -> bool:
        """Tickets of candidate `s` unreported after ticket_timeout_s are written off, one new ticket each (so a
        worker that died cannot stop the extension). Always False: a predicate helper of _wait."""
        if s.pending is not None:
            now = self._clock()
            for serial in [n for n, at in s.issued_at.items() if now - at > self.ticket_timeout_s]:
                del s.issued_at[serial]
                slot = s.issued.pop(serial)
                if slot not in s.settled:  # a settled candidate needs no outcome in its place
                    s.pending.append(slot)
                s.written_off.add(serial)
        return False

    def train_final(self, task_states: Sequence[State]) -> bool:
        """After P_i met P_task: train from the task start until the last final_window outcomes succeed >=
        mastery_threshold. Returns True when reached (blocks until then)."""
        with self._cv:
            self._phase_index += 1
            self._state, self._message, self._step_size = 'final', 'training from the task start', 0
            s = self._publish(task_states, 'final', self._phase_index)
        self._changed()
        with self._cv:
            self._wait(lambda: self._window_mastered(s))
        return True

    def finish(self, status: str, message: str, task_states: Optional[Sequence[State]] = None) -> None:
        """End of the loop: 'done' keeps handing out the task start (counted in a window, for the status);
        'failed' stops handing out starts."""
        if status not in ('done', 'failed'):
            raise ValueError(f'finish: status {status!r}')
        with self._cv:
            self._state, self._message = status, message
            if status == 'done' and task_states:
                self._publish(task_states, 'task', self._phase_index)
            elif status == 'failed':
                self._active = self._counted = None
            self._cv.notify_all()
        self._changed()

    @property
    def closed(self) -> bool:
        return self._closed

    def close(self) -> None:
        with self._cv:
            self._closed = True
            self._cv.notify_all()

    def wait_until(self, predicate: Callable[[Status], bool], timeout_s: float) -> Status:
        """Test helper and launcher aid: block until predicate(status) holds (TimeoutError after timeout_s)."""
        deadline = time.monotonic() + timeout_s
        while True:
            status = self.status()
            if predicate(status):
                return status
            if time.monotonic() > deadline:
                raise TimeoutError(f'curriculum status still {status} after {timeout_s} s')
            with self._cv:
                self._cv.wait(timeout=0.05)

    # ------------------------------------------------------------------ status
    def status(self) -> Status:
        with self._cv:
            # while a candidate is measured, report the phase it extends, not the candidate's set of one
            s = self._phase_set if self._state == 'extending' and self._phase_set is not None else (
                self._counted if self._counted is not None else self._active)
            rate, k = 0.0, 0
            if s is not None:
                k = len(s.states)
                if s.tracker is not None:
                    rate = s.tracker.success_rate
                elif s.window:
                    rate = float(np.mean(s.window))
            iterations = len(s.outcomes) if s is not None and s.kind in ('phase', 'final', 'task') else 0
            return Status(self._state, self._phase_index, k, self._step_size, iterations, rate,
                          self._keyframe_jumps, self._keyframes_left, self._message, self._reported,
                          self._refused)

    def _changed(self) -> None:
        if self.on_change is not None:
            self.on_change(self.status())
