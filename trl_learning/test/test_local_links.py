"""The embedded engine's links (trl_learning.local_links): tickets and reports over a worker's pipe reach the same
CurriculumService the curriculum node wraps, with its refusals, and the hints a worker computes from the published
weights are the tendency node's (TendencyService.hints) for the same weights and observations."""
import multiprocessing

import numpy as np
import pytest

from trl_learning import local_links
from trl_learning.a3c import EpisodeOutcome
from trl_learning.curriculum_service import CurriculumClosed, CurriculumService
from trl_learning.local_links import (LocalHints, LocalOutcomeSink, LocalStartSource, SharedTendencyWeights,
                                      TicketDesk, bind_worker, follow_status)
from trl_learning.tendency import TendencyClassifier
from trl_learning.tendency_inputs import ClassifierInputs
from trl_learning.tendency_service import TendencyService

CTX = multiprocessing.get_context('spawn')


class Log:
    def __init__(self):
        self.lines = []

    def info(self, m):
        self.lines.append(m)

    warning = error = info


def _publish_phase(service, states):
    """train_phase in a thread of its own, as the loop runs it (it ends when the service is closed)."""
    import threading

    def run():
        try:
            service.train_phase(states)
        except CurriculumClosed:
            pass
    threading.Thread(target=run, daemon=True).start()


def _wait(predicate, what, timeout=5.0):
    import time
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, what
        time.sleep(0.01)


@pytest.fixture
def desk_and_service():
    service = CurriculumService(mastery_threshold=0.8, phase_episode_budget=100)
    desk = TicketDesk(CTX, 2, service, None, Log()).start()
    bind_worker(1, desk.worker_ends[1])
    yield desk, service
    desk.close()
    local_links._BOUND.clear()


def test_a_ticket_comes_over_the_pipe_and_its_report_is_counted_once(desk_and_service):
    desk, service = desk_and_service
    _publish_phase(service, ['a', 'b'])
    _wait(lambda: service.status().state == 'training', 'phase 1 published')
    ticket = LocalStartSource().sample(None)
    assert ticket.state in ('a', 'b') and ticket.phase_index == 1 and ticket.max_steps == 0
    hook = LocalOutcomeSink(submit=False)
    outcome = EpisodeOutcome(0, ticket.start_id, True, 3, 1.0, 1.0, 0, phase_index=ticket.phase_index)
    hook.on_episode(outcome, None)
    _wait(lambda: service.status().iterations == 1, 'the report counted')
    hook.on_episode(outcome, None)  # replayed: refused there, counted here, the desk goes on
    forged = EpisodeOutcome(0, ticket.start_id + 999, True, 3, 1.0, 1.0, 0, phase_index=1)
    hook.on_episode(forged, None)
    _wait(lambda: desk.refused == 2, 'both refusals counted')
    assert service.status().iterations == 1 and service.status().refused_outcomes == 2
    assert LocalStartSource().sample(None).start_id != ticket.start_id  # the desk still answers
    service.close()


def test_before_the_first_phase_the_worker_asks_again_until_there_is_a_start(desk_and_service):
    desk, service = desk_and_service
    import threading
    got = []
    asker = threading.Thread(target=lambda: got.append(LocalStartSource().sample(None)), daemon=True)
    asker.start()
    asker.join(0.3)
    assert not got  # nothing to hand out yet: it waits (SampleStart's refusal, asked again)
    _publish_phase(service, ['only'])
    asker.join(5)
    assert got and got[0].state == 'only'
    service.close()


def test_without_a_curriculum_every_ticket_is_the_task_start():
    desk = TicketDesk(CTX, 1).start()
    try:
        bind_worker(0, desk.worker_ends[0])
        ticket = LocalStartSource().sample(None)
        assert (ticket.start_id, ticket.state) == (0, None)
    finally:
        desk.close()
        local_links._BOUND.clear()


def _tendency(shape=(5, 5)):
    inputs = ClassifierInputs(shape, 'mono8', 'maze_codes', 10000)
    classifier = TendencyClassifier(inputs.net_shape, 'centered', epochs=3, seed=1)
    return TendencyService(classifier, 'centered', None, True, Log()), inputs


def _frames(rng, n, shape=(5, 5)):
    return [rng.integers(0, 5, size=shape).astype(np.uint8) for _ in range(n)]


def test_local_hints_are_the_tendency_services_for_the_same_weights_and_observations():
    rng = np.random.default_rng(0)
    service, inputs = _tendency()
    weights = SharedTendencyWeights(CTX, inputs.net_shape)
    service.on_weights = lambda: weights.publish(service.classifier)
    weights.publish(service.classifier)
    hints = LocalHints(weights, (5, 5), 'mono8', 'maze_codes', 'centered')
    frames = _frames(rng, 30)
    batch = inputs.batch([('mono8', lambda f=f: f) for f in frames])
    assert np.array_equal(hints(np.stack(frames)), np.zeros(30))  # before the first update: no tendency
    on_status = follow_status(service)

    class Status:
        phase_index, state = 1, 'training'
    on_status(Status)
    service.submit(1, [(batch[:15], True), (batch[15:], False)])
    assert service.train(1).success  # on_weights publishes the new weights
    _, expected = service.hints(batch)
    assert not np.allclose(expected, 0.0)
    np.testing.assert_allclose(hints(np.stack(frames)), expected, rtol=0, atol=1e-6)


def test_a_submitted_episode_reaches_the_gate_and_a_stale_one_is_counted():
    rng = np.random.default_rng(1)
    service, inputs = _tendency()
    curriculum = CurriculumService(mastery_threshold=0.8, on_change=follow_status(service))
    desk = TicketDesk(CTX, 1, curriculum, (service, inputs), Log()).start()
    try:
        _publish_phase(curriculum, ['s'])
        _wait(lambda: curriculum.status().state == 'training', 'phase 1 published')
        bind_worker(0, desk.worker_ends[0])
        ticket = LocalStartSource().sample(None)
        hook = LocalOutcomeSink(submit=True)
        frames = _frames(rng, 7)
        hook.on_episode(EpisodeOutcome(0, ticket.start_id, True, 6, 1.0, 1.0, 0, phase_index=1), frames)
        _wait(lambda: service.classifier.held_observations == 7, 'the episode held')
        hook.on_episode(EpisodeOutcome(0, ticket.start_id, True, 6, 1.0, 1.0, 0, phase_index=5), frames)
        _wait(lambda: desk.stale_episodes == 1, 'a far-future phase refused by the gate')
        assert service.classifier.held_observations == 7
    finally:
        curriculum.close()
        desk.close()
        local_links._BOUND.clear()
