"""The embedded engine's links (no rclpy): A3C worker processes meet the curriculum and tendency cores of the main
process without DDS. They are the calls the node suite makes, carried another way:

- SampleStart, ReportOutcome, SubmitEpisodes: one pipe per worker process, served in the main process by
  `TicketDesk` (a thread over all pipes) into the same CurriculumService and TendencyService the nodes wrap, so
  a forged, replayed or stale report is refused there exactly as over ROS;
- EvaluateTendency: the worker computes its hints itself (`LocalHints`) from the classifier's weights, which the
  main process publishes into shared memory after every update (`SharedTendencyWeights`); the frames are laid
  out by the tendency node's own ClassifierInputs, so the hints are the ones ~/evaluate would give.

Objects handed to A3C.train are picklable (workers are spawned): a worker's pipe end is bound to its process by
the env factory (`bind_worker`), the first thing a worker makes, as the node suite's WorkerLink is.
"""
import multiprocessing.connection
import threading
import time
from typing import Callable, Optional

import numpy as np
import torch

from trl_learning.a3c import EpisodeOutcome
from trl_learning.start_tickets import TASK_START, EpisodeSink, StartTicket
from trl_learning.tendency import TendencyClassifier, TendencyNet
from trl_learning.tendency_hints import HintModel

SAMPLE_RETRY_S = 0.05  # a worker's wait between asks while there is no start (before phase 1): Endpoints' too


class TicketDesk:
    """The main process's side of the workers' pipes: a thread that answers 'sample' with a StartTicket (None
    while the curriculum has none to hand out) and takes 'report' and 'submit' without an answer, as the nodes
    do (the suite's workers send those without waiting). `service`: the CurriculumService (None: no curriculum,
    every episode from the task start); `tendency`: (TendencyService, ClassifierInputs) of variant trl, else None.
    Refused and stale reports are counted (`refused`, `stale_episodes`), never raised into the workers."""

    def __init__(self, ctx, workers: int, service=None, tendency=None, logger=None):
        pipes = [ctx.Pipe() for _ in range(workers)]
        self.worker_ends = [theirs for _, theirs in pipes]
        self._mine = [mine for mine, _ in pipes]
        self.service, self.tendency, self.log = service, tendency, logger
        self.refused = self.stale_episodes = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, name='ticket_desk', daemon=True)

    def start(self) -> 'TicketDesk':
        self._thread.start()
        return self

    def close(self) -> None:
        self._stop.set()
        if self._thread.ident is not None:
            self._thread.join(timeout=5)
        for conn in self._mine + self.worker_ends:
            conn.close()

    def _serve(self) -> None:
        open_ends = list(self._mine)
        while open_ends and not self._stop.is_set():
            for conn in multiprocessing.connection.wait(open_ends, timeout=0.2):
                try:
                    message = conn.recv()
                except (EOFError, OSError):  # the worker is gone: its pipe is done
                    open_ends.remove(conn)
                    continue
                try:
                    self._handle(conn, message)
                except Exception as exc:  # a bug must not end the desk: every other worker would hang on it
                    if self.log is not None:
                        self.log.error(f'ticket desk: {message[0]}: {type(exc).__name__}: {exc}')
                    if message[0] == 'sample':
                        conn.send(None)

    def _handle(self, conn, message) -> None:
        kind = message[0]
        if kind == 'sample':
            conn.send(self._ticket(message[1]))
        elif kind == 'report':
            _, start_id, phase, success, steps = message
            if self.service is None:  # no curriculum (a baseline's own starts): nobody counts outcomes
                return
            try:
                self.service.report(start_id, phase, success, steps)
            except ValueError:
                self.refused += 1  # stale (the phase moved on while the episode ran) or refused: counted there
        elif kind == 'submit':
            _, phase, observations, success = message
            service, inputs = self.tendency
            try:
                batch = service.classifier.check_batch(inputs.arrays(observations))
                service.submit(phase, [(batch, success)])
            except ValueError:
                self.stale_episodes += 1  # the gate refuses a phase that is not the curriculum's now
        else:
            raise ValueError(f'unknown request {kind!r}')

    def _ticket(self, worker: int) -> Optional[StartTicket]:
        if self.service is None:
            return TASK_START
        try:
            return self.service.sample(str(worker))
        except ValueError:  # nothing to hand out yet (before phase 1) or the curriculum failed: ask again
            return None


_BOUND = {}  # this worker process's pipe end and worker id (bind_worker)


def bind_worker(worker_id: int, conn) -> None:
    """Called by the env factory in a worker process: the pipe its start source and hook use."""
    _BOUND.update(worker=int(worker_id), conn=conn)


def channel():
    if 'conn' not in _BOUND:
        raise RuntimeError('trl_learning.local_links: no pipe bound in this process; the env factory binds it')
    return _BOUND['conn']


class LocalStartSource:
    """Start tickets from the main process's TicketDesk (SampleStart's part); asks again while there is none."""

    def sample(self, rng) -> StartTicket:
        conn = channel()
        while True:
            conn.send(('sample', _BOUND['worker']))
            ticket = conn.recv()
            if ticket is not None:
                return ticket
            time.sleep(SAMPLE_RETRY_S)


class LocalOutcomeSink(EpisodeSink):
    """ReportOutcome for episodes from a curriculum ticket, and (variant trl) the labelled episode for the
    tendency classifier, sent without waiting, as OutcomeSink does over ROS."""

    def __init__(self, submit: bool):
        self.needs_observations = bool(submit)

    def on_episode(self, outcome: EpisodeOutcome, observations) -> None:
        if outcome.start_id == 0:
            return
        conn = channel()
        conn.send(('report', outcome.start_id, outcome.phase_index, outcome.success, outcome.steps))
        if self.needs_observations and observations:
            conn.send(('submit', outcome.phase_index, np.stack(observations), outcome.success))


class SharedTendencyWeights:
    """The tendency classifier's weights in shared memory, with a version that grows at every publish: the main
    process publishes each change (TendencyService.on_weights), each worker copies them when the version moved."""

    def __init__(self, ctx, net_shape):
        self.net_shape = tuple(net_shape)
        self.net = TendencyNet(self.net_shape)
        self.net.share_memory()
        self.version = ctx.Value('q', 0)
        self.trained = ctx.Value('b', 0)
        self.lock = ctx.Lock()

    def publish(self, classifier: TendencyClassifier, timeout_s: float = 10.0) -> bool:
        """False (nothing published, the workers keep the weights they have) when the lock is not free within
        `timeout_s`: a worker killed while copying (a stop, A3C's watch_worker) would hold it forever, and the
        caller holds the tendency service's lock."""
        if not self.lock.acquire(timeout=timeout_s):
            return False
        try:
            with torch.no_grad():
                for mine, theirs in zip(self.net.state_dict().values(), classifier.net.state_dict().values()):
                    mine.copy_(theirs)
            self.trained.value = int(classifier.trained)
            self.version.value += 1
            return True
        finally:
            self.lock.release()

    def read_into(self, model: HintModel, seen: int) -> int:
        """Install the weights in `model` if they changed since version `seen`; returns the version it holds."""
        if self.version.value == seen:
            return seen
        with self.lock:
            model.load(self.net.state_dict(), bool(self.trained.value))
            return self.version.value


class LocalHints:
    """hint_fn of the hybrid reward (EvaluateTendency's part), in the worker: a HintModel fed from the shared
    weights (trl_learning.tendency_hints: the hints ~/evaluate gives for the same weights and frames)."""

    def __init__(self, weights: SharedTendencyWeights, obs_shape, encoding: str, observation_encoding: str,
                 hint_mapping: str):
        self.weights, self.layout = weights, (tuple(obs_shape), encoding, observation_encoding, hint_mapping)
        self.model = None
        self.seen = -1

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        if self.model is None:  # built in the worker process, not pickled to it
            self.model = HintModel(*self.layout)
        self.seen = self.weights.read_into(self.model, self.seen)
        return self.model(observations)


class LocalTendency:
    """The curriculum loop's classifier in the embedded engine (what RemoteTendency is to the node suite): the
    workers' episodes reach it through the TicketDesk; after each phase the loop asks for the update, trained here
    by the TendencyService, whose on_weights publishes the new weights to the workers."""

    held_observations = 0

    def __init__(self, service, curriculum, logger, closed: Callable[[], bool] = lambda: False):
        self.service, self.curriculum, self.log, self.closed = service, curriculum, logger, closed

    def add_episode(self, observations, success):  # never called: PhaseTraining.episodes is empty here
        raise RuntimeError('embedded engine: episodes reach the tendency service from the workers')

    def hints(self, observations):  # handed to the trainer, which does not call it: the workers hint themselves
        raise RuntimeError('embedded engine: hints are computed by the policy workers')

    def update(self) -> None:
        phase = self.curriculum.status().phase_index
        started = time.monotonic()

        def on_epoch(epoch, epochs, loss):
            if epoch == epochs or epoch % 5 == 0:
                self.log.info(f'tendency update of phase {phase}: epoch {epoch}/{epochs}, loss {loss:.3f}')
            return not self.closed()

        r = self.service.train(phase, on_epoch)  # the new weights reach the workers through on_weights
        if r.success:
            self.log.info(f'tendency trained on phase {phase}: {r.samples} of {r.held} observations, loss '
                          f'{r.loss:.3f}, accuracy {r.accuracy:.2f}, {time.monotonic() - started:.1f} s')
        else:
            self.log.warning(f'tendency update of phase {phase} refused: {r.message}')


def follow_status(tendency_service) -> Callable:
    """The curriculum's status, as the tendency node follows ~/phase_status: its gate and rollback
    (TendencyService.on_status)."""
    def on_status(status) -> None:
        tendency_service.on_status(int(status.phase_index), status.state)
    return on_status
