"""The curriculum service: Alg. 1-3 driven by asynchronous workers' outcomes, as curriculum_node runs it.

The loop runs in a thread over the toy chain; "workers" are threads that sample tickets, run an episode with
a tabular learner and report. No ROS: the node adds only message translation.
"""
import threading
import time

import numpy as np
import pytest

from trl_learning.curriculum_service import SERIAL_BITS, CurriculumClosed, CurriculumService
from trl_learning.toy_chain import ChainMDP, TabularQTrainer
from trl_learning.trl_config import TRLConfig
from trl_learning.trl_loop import run_curriculum

LENGTH = 12


class RemoteTendency:
    """Stands in for the tendency node's train service: counts the updates the loop asks for."""

    held_observations = 0

    def __init__(self):
        self.updates = 0

    def add_episode(self, observations, success):
        raise AssertionError('the service trainer hands over no episodes itself')

    def update(self):
        self.updates += 1

    def hints(self, observations):
        return np.zeros(len(observations))


def _workers(service, trainer, stop, count=2):
    lock = threading.Lock()
    tally = {'reported': 0, 'stale': 0}

    def work():
        while not stop.is_set():
            try:
                ticket = service.sample('w')
            except ValueError:
                stop.wait(0.001)
                continue
            with lock:  # one tabular learner shared by the "workers"
                episode = trainer.run_episode(ticket.state)
            try:
                service.report(ticket.start_id, ticket.phase_index, episode.success, len(episode.observations))
                tally['reported'] += 1
            except ValueError:
                tally['stale'] += 1
    threads = [threading.Thread(target=work, daemon=True) for _ in range(count)]
    for t in threads:
        t.start()
    return threads, tally


def test_the_loop_reaches_the_task_start_from_worker_outcomes():
    cfg = TRLConfig(phase_size=6, max_walk_steps=6, seed=1, max_phases=60)
    env = ChainMDP(length=LENGTH, max_steps=5 * LENGTH)
    trainer = TabularQTrainer(env, cfg, seed=1)
    statuses = []
    service = CurriculumService(cfg.mastery_threshold, phase_episode_budget=800, final_window=10,
                                on_change=statuses.append)
    tendency = RemoteTendency()
    stop = threading.Event()
    threads, tally = _workers(service, trainer, stop)
    try:
        result = run_curriculum(env, service, cfg, tendency=tendency,
                                on_phase_start=lambda s: service.announce(s.step_size, s.keyframe_jumps,
                                                                          s.keyframes_left))
        assert result.status == 'done', result.message
        assert service.train_final(env.task_start_states())
        service.finish('done', result.message, env.task_start_states())
        ticket = service.sample()
        assert ticket.state == 0  # when done the workers keep getting the task start
    finally:
        stop.set()
        for t in threads:
            t.join(2)
    assert tendency.updates == len(result.phases)  # the classifier is updated after every phase
    assert all(p.iterations >= 1 for p in result.phases)
    indices = [s.phase_index for s in statuses]
    assert indices == sorted(indices) and indices[-1] == len(result.phases) + 1  # + the final stage
    assert {s.state for s in statuses} >= {'training', 'extending', 'final', 'done'}
    assert tally['reported'] > sum(p.iterations for p in result.phases)  # candidates were measured too


def test_sample_round_robins_and_every_ticket_has_an_id_of_its_own():
    service = CurriculumService(0.8)
    with pytest.raises(ValueError, match='waiting'):
        service.sample()
    result = {}
    t = threading.Thread(daemon=True, target=lambda: result.setdefault('r', service.train_phase(['a', 'b', 'c'])))
    t.start()
    service.wait_until(lambda s: s.state == 'training', 5)
    tickets = [service.sample() for _ in range(4)]
    assert [x.state for x in tickets] == ['a', 'b', 'c', 'a']
    assert len({x.start_id >> SERIAL_BITS for x in tickets}) == 1  # one start set: one generation
    assert len({x.start_id for x in tickets}) == 4  # but 'a' handed out twice gets two ids
    for x in tickets[:3]:
        service.report(x.start_id, x.phase_index, True)
    t.join(5)
    assert result['r'].mastered and result['r'].iterations == 3


def _five_starts_handed_out_twice(service):
    """Train a phase of 5 starts in a thread; hand out each start twice. Returns the thread, its result box and
    the two rounds of start ids (slots 0..4, then 0..4 again)."""
    out = {}
    t = threading.Thread(daemon=True, target=lambda: out.setdefault('r', service.train_phase(list(range(5)))))
    t.start()
    service.wait_until(lambda s: s.state == 'training', 5)
    first = [service.sample().start_id for _ in range(5)]
    again = [service.sample().start_id for _ in range(5)]
    return t, out, first, again


def test_mastery_needs_the_latest_outcome_of_most_starts():
    service = CurriculumService(0.8, phase_episode_budget=50)
    t, out, ids, again = _five_starts_handed_out_twice(service)  # again: slots 0..4 once more, new ids
    for i in ids[:3]:
        assert not service.report(i, 1, True)    # 3/5: slot 4, untried, counts as a failure
    assert not service.report(ids[3], 1, False)
    assert not service.report(again[0], 1, False)  # slot 0's latest is now a failure: 2/5
    assert service.status().success_rate == pytest.approx(0.4)
    assert not service.report(again[3], 1, True)   # 3/5
    assert service.report(ids[4], 1, True)         # 4/5 = 0.8: mastered, the phase ends
    t.join(5)
    assert out['r'].mastered and out['r'].iterations == 7


def test_mastery_holds_the_outcome_of_the_episode_that_began_last_not_the_one_reported_last():
    # With many lanes a failing episode (its whole step limit) reports long after a quick success from the same
    # start that began later, on a newer policy: the late failure must not overwrite that success.
    service = CurriculumService(0.8, phase_episode_budget=50)
    t, out, first, later = _five_starts_handed_out_twice(service)  # later: slots 0..4 again, begun after
    for i in later[:3]:
        assert not service.report(i, 1, True)               # slots 0-2 succeed: 3/5
    for i in first[:3]:
        assert not service.report(i, 1, False)              # the earlier episodes of slots 0-2 fail, late
    assert service.status().success_rate == pytest.approx(0.6)  # still 3/5 (the old rule: 0/5)
    assert service.report(later[3], 1, True)                # 4/5: mastered
    t.join(5)
    assert out['r'].mastered and out['r'].iterations == 7


def test_bad_and_stale_reports_are_refused_and_not_counted():
    published = []  # every status change is announced (the node publishes ~/phase_status), refusals too
    service = CurriculumService(0.8, phase_episode_budget=3, first_generation=1,
                                on_change=lambda s: published.append(s.refused_outcomes))
    out = {}
    t = threading.Thread(daemon=True, target=lambda: out.setdefault('r', service.train_phase(['a', 'b'])))
    t.start()
    service.wait_until(lambda s: s.state == 'training', 5)
    ticket = service.sample()
    assert ticket.start_id == 1 << SERIAL_BITS  # generation 1, serial 0
    made_up = [7 << SERIAL_BITS, (1 << SERIAL_BITS) | 1, (1 << SERIAL_BITS) | 9, 0, 2 ** 64 - 1]
    for start_id in made_up:  # never handed out: other generations, serials not yet issued
        with pytest.raises(ValueError, match='never handed out'):
            service.report(start_id, 1, True)
    with pytest.raises(ValueError, match='phase_index 4'):
        service.report(ticket.start_id, 4, True)
    assert service.status().iterations == 0 and service.status().refused_outcomes == 6
    assert published[-6:] == [1, 2, 3, 4, 5, 6]  # each refusal announced as it came
    service.report(ticket.start_id, 1, True)
    for _ in range(3):  # a replayed report counts once: it cannot fake mastery
        with pytest.raises(ValueError, match='reported already'):
            service.report(ticket.start_id, 1, True)
    status = service.status()
    assert status.iterations == 1 and status.success_rate == 0.5 and status.refused_outcomes == 9  # 1 of 2 slots
    for _ in range(2):
        x = service.sample()
        service.report(x.start_id, 1, False)
    t.join(5)
    assert not out['r'].mastered and out['r'].iterations == 3   # the budget ended the phase
    with pytest.raises(ValueError, match='stale'):
        service.report(x.start_id, 1, True)
    announced = len(published)
    with pytest.raises(ValueError, match='stale'):
        service.report(x.start_id, 1, True)
    assert service.status().refused_outcomes == 9 and len(published) == announced  # a stale outcome is no offence
    idle = service.sample()  # between phases: old starts, tickets of the next phase
    assert idle.phase_index == 2 and idle.state in ('a', 'b')


def test_success_rate_counts_the_first_m_outcomes_of_the_candidate():
    service = CurriculumService(0.8)
    out = {}
    t = threading.Thread(daemon=True, target=lambda: out.setdefault('rate', service.success_rate('cand', 4)))
    t.start()
    service.wait_until(lambda s: service._counted is not None, 5)
    for success in (True, False, False, True, True):
        ticket = service.sample()
        assert ticket.state == 'cand' and ticket.phase_index == 1
        try:
            service.report(ticket.start_id, ticket.phase_index, success)
        except ValueError:
            pass  # the fifth comes after the measurement ended: stale
    t.join(5)
    assert out['rate'] == 0.5
    assert service.status().message == ('extending P_0: 1 candidate measured, the last SuccessRate 0.50; env steps '
                                        'measuring 0, training 0')


def test_close_wakes_a_waiting_loop():
    service = CurriculumService(0.8)
    errors = []

    def loop():
        try:
            service.train_phase(['a'])
        except CurriculumClosed as exc:
            errors.append(exc)
    t = threading.Thread(target=loop, daemon=True)
    t.start()
    service.wait_until(lambda s: s.state == 'training', 5)
    service.close()
    t.join(5)
    assert not t.is_alive() and errors


def test_a_failed_curriculum_hands_out_nothing():
    service = CurriculumService(0.8)
    service.finish('failed', '5 extensions in a row failed')
    with pytest.raises(ValueError, match='failed .5 extensions'):
        service.sample()


def test_a_resumed_curriculum_trains_on_its_last_phase_while_it_extends_it():
    """After a stop, the loop goes on with P_i's extension: the workers get P_i's starts (uncounted) between the
    candidates' rollouts, as before the stop, and the status says so (it said 'waiting' with nothing handed out)."""
    service = CurriculumService(0.8)
    service.resume_at(3, ['a', 'b'])
    status = service.status()
    assert (status.state, status.phase_index, status.k) == ('extending', 3, 2) and 'resumed' in status.message
    tickets = [service.sample() for _ in range(4)]
    assert [t.state for t in tickets] == ['a', 'b', 'a', 'b'] and {t.phase_index for t in tickets} == {4}
    with pytest.raises(ValueError, match='not counted'):  # trained on, not counted (as between phases)
        service.report(tickets[0].start_id, 4, True)
    out = {}
    t = threading.Thread(daemon=True, target=lambda: out.setdefault('rate', service.success_rate('cand', 2)))
    t.start()
    service.wait_until(lambda s: service._counted is not None, 5)
    for success in (True, False):
        ticket = service.sample()
        assert ticket.state == 'cand'
        service.report(ticket.start_id, ticket.phase_index, success)
    t.join(5)
    assert out['rate'] == 0.5 and service.sample().state in ('a', 'b')  # back to P_i after the candidate
    assert service.status().state == 'extending' and service.status().k == 2


def test_a_resumed_extension_counts_on_from_its_saved_candidates():
    service = CurriculumService(0.8)
    service.resume_at(2, ['a'], candidates=63)
    assert service.status().message == 'resumed after phase 2, its extension at 63 candidates'
    out = {}
    t = threading.Thread(daemon=True, target=lambda: out.setdefault('rate', service.success_rate('cand', 1)))
    t.start()
    service.wait_until(lambda s: service._counted is not None, 5)
    ticket = service.sample()
    service.report(ticket.start_id, ticket.phase_index, True)
    t.join(5)
    assert service.status().message == ('extending P_2: 64 candidates measured, the last SuccessRate 1.00; env steps '
                                        'measuring 0, training 0')


def test_a_finished_curriculum_resumes_with_nothing_to_extend():
    service = CurriculumService(0.8)
    service.resume_at(5)
    assert service.status().state == 'waiting' and service.status().phase_index == 5
    with pytest.raises(ValueError, match='no start state'):
        service.sample()


def _measure(service, rollouts):
    """success_rate(cand, rollouts) in a thread; returns (thread, out) once the candidate is published."""
    out = {}
    t = threading.Thread(daemon=True, target=lambda: out.setdefault('rate', service.success_rate('cand', rollouts)))
    t.start()
    service.wait_until(lambda s: service._counted is not None, 5)
    return t, out


def _measure_all(service, states, rollouts, **kwargs):
    """success_rates(states, rollouts, **kwargs) in a thread; returns (thread, out) once the batch is published."""
    out = {}
    t = threading.Thread(daemon=True, target=lambda: out.setdefault(
        'rates', service.success_rates(states, rollouts, **kwargs)))
    t.start()
    service.wait_until(lambda s: service._counted is not None, 5)
    return t, out


def test_success_rate_is_the_mean_of_exactly_m_tickets_whatever_order_their_outcomes_arrive_in():
    """Successes end in a few steps, failures run a whole episode: with the candidate open to every lane, the
    first m outcomes to arrive were the quick successes (16 lanes on maze40: almost every candidate measured
    1.0). The candidate gets m tickets; the other lanes train on P_i's idle starts meanwhile."""
    service = CurriculumService(0.8)
    service.resume_at(3, ['a', 'b'])  # extending P_3: idle starts 'a', 'b'
    t, out = _measure(service, 4)
    tickets = [service.sample() for _ in range(4)]
    assert [x.state for x in tickets] == ['cand'] * 4
    others = [service.sample() for _ in range(6)]  # lanes that finish first get idle starts, not the candidate
    assert {x.state for x in others} == {'a', 'b'}
    for other in others:  # their quick successes are not the candidate's
        with pytest.raises(ValueError, match='not counted'):
            service.report(other.start_id, other.phase_index, True)
    for ticket, success in zip(tickets[1:], (True, True, True)):
        service.report(ticket.start_id, ticket.phase_index, success)
    time.sleep(0.6)
    assert t.is_alive()  # the first ticket's episode (a failure, 1,600 steps) is still running
    service.report(tickets[0].start_id, tickets[0].phase_index, False)
    t.join(5)
    assert out['rate'] == 0.75  # the old rule (first 4 outcomes to arrive, lanes free to take more) said 1.0
    assert service.status().refused_outcomes == 0


def test_a_candidate_ticket_never_reported_is_written_off_and_replaced():
    now = [0.0]
    service = CurriculumService(0.8, ticket_timeout_s=60.0, clock=lambda: now[0])
    service.resume_at(1, ['a'])
    t, out = _measure(service, 2)
    lost, kept = service.sample(), service.sample()
    assert service.sample().state == 'a'  # both tickets out
    service.report(kept.start_id, kept.phase_index, True)
    now[0] = 61.0  # the lost ticket's worker died
    deadline = time.monotonic() + 5
    while not service._counted.pending and time.monotonic() < deadline:
        time.sleep(0.05)
    replacement = service.sample()
    assert replacement.state == 'cand' and replacement.start_id != lost.start_id
    with pytest.raises(ValueError, match='written off'):
        service.report(lost.start_id, lost.phase_index, True)  # late: not counted, and no offence
    service.report(replacement.start_id, replacement.phase_index, False)
    t.join(5)
    assert out['rate'] == 0.5 and service.status().refused_outcomes == 0


def test_ticket_timeout_must_be_positive():
    with pytest.raises(ValueError, match='ticket_timeout_s = 0'):
        CurriculumService(0.8, ticket_timeout_s=0)


@pytest.mark.parametrize('limit', [0, 120])
def test_only_a_candidates_tickets_carry_the_candidate_step_limit(limit):
    """candidate_max_steps (0: the task's limit, the paper's) is set on the m tickets that measure a candidate;
    P_i's idle starts handed out meanwhile, and the phase's own starts, keep the task's limit."""
    service = CurriculumService(0.8, candidate_max_steps=limit)
    service.resume_at(2, ['a', 'b'])
    idle = service.sample()
    t, out = _measure(service, 2)
    tickets = [service.sample() for _ in range(2)]
    during = service.sample()
    assert [x.state for x in tickets] == ['cand', 'cand'] and during.state in ('a', 'b')
    assert [x.max_steps for x in tickets] == [limit, limit]
    assert idle.max_steps == during.max_steps == 0
    for ticket in tickets:  # a capped episode reports a failure like any other
        service.report(ticket.start_id, ticket.phase_index, False, steps=limit)
    t.join(5)
    assert out['rate'] == 0.0


def test_a_negative_candidate_step_limit_is_refused():
    with pytest.raises(ValueError, match="candidate_max_steps = -1: must be >= 0"):
        CurriculumService(0.8, candidate_max_steps=-1)


def test_every_reported_env_step_is_accounted_to_its_phase_as_training_or_measuring():
    """Issue 28's accounting: P_1's episodes are phase 1's training; while P_1 is extended, the candidate's m
    episodes are phase 2's measuring and the idle starts trained meanwhile phase 2's training; a stale report
    (an episode that ran on after its set was replaced) still spent its steps; a report refused as never handed
    out or as a replay spent none. The sum over phases is every step reported."""
    service = CurriculumService(mastery_threshold=0.5, phase_episode_budget=3)
    spent = 0
    phase = threading.Thread(daemon=True, target=lambda: service.train_phase(['a']))
    phase.start()
    service.wait_until(lambda s: s.state == 'training', 5)
    late = service.sample()  # begun in phase 1, reported after its set was replaced
    for steps in (5, 7, 9):
        ticket = service.sample()
        service.report(ticket.start_id, ticket.phase_index, False, steps)
        spent += steps
    phase.join(5)
    assert service.env_steps(1) == (21, 0)
    with pytest.raises(ValueError, match='stale'):
        service.report(late.start_id, late.phase_index, True, 11)
    spent += 11
    measured = threading.Thread(daemon=True, target=lambda: service.success_rate('cand', 2))
    measured.start()
    service.wait_until(lambda s: service._counted is not None, 5)
    tickets = [service.sample() for _ in range(3)]  # 2 of the candidate, then an idle start of P_1
    assert [t.state for t in tickets] == ['cand', 'cand', 'a'] and {t.phase_index for t in tickets} == {2}
    with pytest.raises(ValueError, match='stale'):
        service.report(tickets[2].start_id, 2, True, 4)  # idle: acknowledged, not counted, spent
    for t, steps in zip(tickets[:2], (30, 40)):
        service.report(t.start_id, t.phase_index, True, steps)
    measured.join(5)
    with pytest.raises(ValueError, match='never handed out'):
        service.report(tickets[0].start_id + 50, 2, True, 1000)
    spent += 4 + 30 + 40
    assert service.env_steps(1) == (21 + 11, 0) and service.env_steps(2) == (4, 70)
    assert sum(sum(service.env_steps(i)) for i in range(4)) == spent
    assert 'env steps measuring 70, training 4' in service.status().message


def test_success_rates_hands_each_candidate_exactly_m_tickets_interleaved_then_idle_starts():
    service = CurriculumService(0.8)
    service.resume_at(3, ['a'])
    t, out = _measure_all(service, ['x', 'y'], 2)
    tickets = [service.sample() for _ in range(4)]
    assert [x.state for x in tickets] == ['x', 'y', 'x', 'y']
    assert service.sample().state == 'a'  # both candidates' tickets out: an idle start
    for ticket, success in zip(tickets, (True, False, True, True)):
        service.report(ticket.start_id, ticket.phase_index, success)
    t.join(5)
    assert out['rates'] == [1.0, 0.5] and service.status().refused_outcomes == 0


def test_a_lost_ticket_of_a_batch_is_handed_out_again_for_the_same_candidate():
    now = [0.0]
    service = CurriculumService(0.8, ticket_timeout_s=60.0, clock=lambda: now[0])
    service.resume_at(1, ['a'])
    t, out = _measure_all(service, ['x', 'y'], 1)
    x, y = service.sample(), service.sample()
    service.report(y.start_id, y.phase_index, True)
    now[0] = 61.0  # x's worker died
    deadline = time.monotonic() + 5
    while not service._counted.pending and time.monotonic() < deadline:
        time.sleep(0.05)
    again = service.sample()
    assert again.state == 'x' and again.start_id != x.start_id
    service.report(again.start_id, again.phase_index, False)
    t.join(5)
    assert out['rates'] == [0.0, 1.0]


@pytest.mark.parametrize('learning', ['all', 'none', 'gains', 'actor_gains'])
def test_only_a_candidates_tickets_carry_candidate_learning(learning):
    service = CurriculumService(0.8, candidate_learning=learning)
    service.resume_at(2, ['a'])
    assert service.sample().learning == 'all'  # P_i's idle start
    t, out = _measure(service, 1)
    candidate, idle = service.sample(), service.sample()
    assert (candidate.state, candidate.learning) == ('cand', learning) and idle.learning == 'all'
    service.report(candidate.start_id, candidate.phase_index, True)
    t.join(5)
    assert out['rate'] == 1.0


def test_candidate_lanes_bounds_the_candidates_tickets_out_at_once_the_other_lanes_train_on_p_i():
    service = CurriculumService(0.8, candidate_lanes=2)
    service.resume_at(1, ['a'])
    t, out = _measure_all(service, ['x', 'y'], 2)
    first = [service.sample() for _ in range(3)]
    assert [x.state for x in first] == ['x', 'y', 'a']  # two out: the third lane gets an idle start
    service.report(first[0].start_id, first[0].phase_index, True)
    second = [service.sample() for _ in range(2)]
    assert [x.state for x in second] == ['x', 'a']  # one came back: one more candidate ticket, no more
    for ticket, success in ((first[1], False), (second[0], True)):
        service.report(ticket.start_id, ticket.phase_index, success)
    y = service.sample()
    assert y.state == 'y'
    t.join(0.2)
    assert t.is_alive()  # y's second ticket is out, unreported
    service.report(y.start_id, y.phase_index, True)
    t.join(5)
    assert out['rates'] == [1.0, 0.5] and service.status().refused_outcomes == 0


@pytest.mark.parametrize('bad,match', [({'candidate_learning': 'some'}, 'all, none, gains'),
                                       ({'candidate_lanes': -1}, '>= 0')])
def test_candidate_options_out_of_range_are_refused_naming_the_range(bad, match):
    with pytest.raises(ValueError, match=match):
        CurriculumService(0.8, **bad)


def test_a_settled_candidates_tickets_left_are_not_handed_out_and_its_rate_is_its_counted_mean():
    """success_rates(..., decided): x settles after 2 outcomes (its other 2 tickets stay in the drawer), y needs
    its 4; the measurement ends without x's ticket still out."""
    service = CurriculumService(0.8)
    service.resume_at(1, ['a'])
    t, out = _measure_all(service, ['x', 'y'], 4, decided=lambda successes, n: n >= 2 and successes == 0)
    first = [service.sample() for _ in range(4)]
    assert [x.state for x in first] == ['x', 'y', 'x', 'y']
    service.report(first[0].start_id, first[0].phase_index, False)
    service.report(first[2].start_id, first[2].phase_index, False)  # x settled: 0 of 2
    rest = [service.sample() for _ in range(3)]
    assert [x.state for x in rest] == ['y', 'y', 'a']  # x's third and fourth are not handed out
    for ticket in [first[1], first[3]] + rest[:2]:
        service.report(ticket.start_id, ticket.phase_index, True)
    t.join(5)
    assert out['rates'] == [0.0, 1.0] and service.status().refused_outcomes == 0


def test_phase_max_steps_caps_p_is_and_its_idle_starts_but_not_the_task_starts():
    service = CurriculumService(0.8, final_window=1, candidate_max_steps=40, phase_max_steps=300)
    service.resume_at(1, ['a'])
    assert service.sample().max_steps == 300  # an idle start of P_1
    t, out = _measure(service, 1)
    candidate, idle = service.sample(), service.sample()
    assert (candidate.max_steps, idle.max_steps) == (40, 300)
    service.report(candidate.start_id, candidate.phase_index, True)
    t.join(5)
    final = threading.Thread(daemon=True, target=lambda: service.train_final(['task']))
    final.start()
    service.wait_until(lambda s: s.state == 'final', 5)
    task = service.sample()
    assert task.state == 'task' and task.max_steps == 0
    service.report(task.start_id, task.phase_index, True)
    final.join(5)
    with pytest.raises(ValueError, match='phase_max_steps = -1'):
        CurriculumService(0.8, phase_max_steps=-1)
