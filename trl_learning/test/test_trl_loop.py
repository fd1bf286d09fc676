"""Alg. 1 end to end on the toy chain, for every variant on the same code path."""

import dataclasses

import numpy as np
import pytest

from trl_learning.curriculum_api import MasteryTracker
from trl_learning.tendency import TendencyClassifier
from trl_learning.toy_chain import ChainMDP, TabularQTrainer
from trl_learning.trl_config import TRLConfig
from trl_learning.trl_loop import meets, run_curriculum

LENGTH = 16


def _run(variant, seed=0, keyframes=None, **kw):
    cfg = TRLConfig(variant=variant, phase_size=8, max_walk_steps=8, seed=seed, max_phases=60, **kw)
    env = ChainMDP(length=LENGTH, max_steps=5 * LENGTH)  # drift ~0.26 cells/step: 15 cells fit in 80
    trainer = TabularQTrainer(env, cfg, seed=seed, max_episodes_per_phase=500)
    tendency = TendencyClassifier((LENGTH,), epochs=3, seed=seed) if variant == 'trl' else None
    return run_curriculum(env, trainer, cfg, tendency=tendency, keyframes=keyframes, record_states=True), trainer


@pytest.mark.parametrize('variant', ['trl', 'rcg', 'plain'])
def test_phases_advance_to_the_task_start(variant):
    result, trainer = _run(variant)
    assert result.status == 'done', result.message
    assert result.phases[0].source == 'goal' and len(result.phases) >= 3
    assert 0 in result.phases[-1].states                  # P_last meets P_task = {0}
    assert all(min(p.states) > 0 for p in result.phases[:-1])  # and no earlier phase did
    # then the final stage, as the node suite's curriculum runs it (curriculum_run.run_to_the_end): train from the
    # task start until mastered (P_last met P_task, but its other starts can make up its 80 % without it)
    trainer.train_phase([0], None, 0.8)
    untrained = TabularQTrainer(ChainMDP(length=LENGTH, max_steps=5 * LENGTH), seed=0).success_rate(0, 40)
    assert trainer.success_rate(0, 40) > untrained + 0.3   # the policy learned the task from its start


def test_trl_keeps_no_history_and_rcg_does():
    trl, _ = _run('trl')
    assert all(p.history_size == 0 and p.tendency_held == 0 for p in trl.phases)
    assert all(p.training_starts == p.size for p in trl.phases)
    rcg, _ = _run('rcg')
    sizes = [p.history_size for p in rcg.phases]
    assert sizes == sorted(sizes) and sizes[-1] == sum(p.size for p in rcg.phases)
    assert all(p.training_starts > p.size for p in rcg.phases[1:])  # old starts replayed


def test_records_hold_no_start_states_unless_asked():
    cfg = TRLConfig(phase_size=8, max_walk_steps=8, max_phases=60)
    env = ChainMDP(length=LENGTH)
    result = run_curriculum(env, TabularQTrainer(env, cfg), cfg, tendency=TendencyClassifier((LENGTH,), epochs=3))
    assert result.status == 'done' and all(p.states == [] for p in result.phases)
    assert 0 in result.final_phase
    assert all(p.extension.states == [] for p in result.phases if p.extension is not None)
    assert any(p.extension is not None for p in result.phases)


def test_fixed_step_size_ablation_runs_the_same_loop():
    result, _ = _run('trl', step_size_mode='fixed', fixed_step_size=3)
    assert result.status == 'done'
    assert {p.step_size for p in result.phases if p.source == 'extension'} == {3}


def test_keyframe_near_the_start_is_jumped_to():
    result, _ = _run('trl', keyframes=[4])
    assert result.keyframe_jumps == 1 and 'keyframe' in [p.source for p in result.phases]


def test_same_seed_same_curriculum():
    a, _ = _run('trl', seed=3)
    b, _ = _run('trl', seed=3)
    assert [(p.source, p.step_size, p.iterations, p.states) for p in a.phases] == \
           [(p.source, p.step_size, p.iterations, p.states) for p in b.phases]


def test_failing_extensions_stop_with_a_clear_status():
    # alpha = 0.98: no candidate's measured success rate (a multiple of 1/10) can lie in (0.98, 1.0)
    result, _ = _run('plain', success_lower=0.98, success_upper=1.0, max_failed_extensions=2,
                     accept_easy_extension=False)
    assert result.status == 'failed' and '2 extensions in a row failed' in result.message
    assert [p.source for p in result.phases] == ['goal', 'retry']


def test_random_walks_stay_in_the_communicating_class():
    env, rng = ChainMDP(length=LENGTH, max_steps=32), np.random.default_rng(0)
    reached = {env.random_walk(int(rng.integers(LENGTH)), 40, rng) for _ in range(2000)}
    assert reached <= set(range(LENGTH)) and {0, LENGTH - 1} <= reached


def test_meets_uses_the_kernel_threshold():
    cfg = TRLConfig()
    assert meets(np.array([[0.0], [5.0]]), np.array([[0.0]]), cfg)
    assert not meets(np.array([[1.0]]), np.array([[0.0]]), cfg)         # k = e^-1 < 0.9
    assert meets(np.array([[0.3]]), np.array([[0.0]]), cfg)             # k = e^-0.09 > 0.9


def test_mastery_counts_untried_starts_as_failures():
    tracker = MasteryTracker(5, 0.8)
    for i in range(4):
        tracker.report(i, True)
    assert tracker.mastered and tracker.success_rate == 0.8
    tracker.report(0, False)
    assert not tracker.mastered
    with pytest.raises(ValueError, match='start index 5'):
        tracker.report(5, True)


def test_mastery_keeps_the_outcome_of_the_episode_that_began_last():
    tracker = MasteryTracker(2, 0.5)
    tracker.report(0, True, order=7)
    tracker.report(0, False, order=3)  # began before the success, reported after it: kept out
    assert tracker.latest[0] and tracker.mastered
    tracker.report(0, False, order=9)  # began later: it is the latest
    assert not tracker.latest[0] and not tracker.mastered
    tracker.report(1, True, order=1)   # each start has its own order
    assert tracker.latest[1]


def test_trl_without_a_classifier_is_refused():
    env = ChainMDP(length=LENGTH)
    with pytest.raises(ValueError, match="needs a tendency classifier"):
        run_curriculum(env, TabularQTrainer(env), TRLConfig(variant='trl'))


def test_a_resumed_curriculum_continues_from_its_last_phase():
    cfg = TRLConfig(variant='plain', phase_size=8, max_walk_steps=8, seed=0, max_phases=60)
    env = ChainMDP(length=LENGTH, max_steps=5 * LENGTH)
    trainer = TabularQTrainer(env, cfg, seed=0, max_episodes_per_phase=500)
    points = []
    full = run_curriculum(env, trainer, cfg, keyframes=[9], on_checkpoint=points.append)
    assert full.status == 'done' and len(points) == len(full.phases)
    point = points[2]  # after phase 3: resume there with the same (trained) policy
    starts = []
    resumed = run_curriculum(env, trainer, cfg, keyframes=[9], resume=point, on_phase_start=starts.append)
    assert resumed.status == 'done', resumed.message
    assert resumed.phases[0].index == point.phases_done + 1 == starts[0].index
    assert resumed.phases[0].source != 'goal'
    # a keyframe set already jumped to is not offered again
    used_before = points[2].keyframes_used
    assert resumed.keyframe_jumps >= len(used_before)
    if used_before:
        assert 'keyframe' not in [p.source for p in resumed.phases]


def test_resume_refuses_an_unknown_keyframe_set():
    cfg = TRLConfig(variant='plain', phase_size=8, max_walk_steps=8)
    env = ChainMDP(length=LENGTH, max_steps=5 * LENGTH)
    from trl_learning.trl_loop import ResumePoint
    with pytest.raises(ValueError, match='keyframe set 3 does not exist'):
        run_curriculum(env, TabularQTrainer(env, cfg), cfg, keyframes=[9],
                       resume=ResumePoint(2, [12], 10.0, [5.0], [3]))


class _MasterOfAll:
    """A trainer whose policy succeeds from everywhere: every candidate is too easy."""

    def __init__(self):
        self.rates_asked = []

    def train_phase(self, starts, hint_fn, threshold):
        from trl_learning.curriculum_api import PhaseTraining
        return PhaseTraining(iterations=len(starts), mastered=True, episodes=[])

    def success_rate(self, state, rollouts):
        self.rates_asked.append(state)
        return 1.0


@pytest.mark.parametrize('probe', [True, False])
def test_when_everything_is_easy_the_task_start_is_probed(probe):
    cfg = TRLConfig(variant='plain', phase_size=4, max_walk_steps=4, max_phases=40, seed=0,
                    probe_task_start_when_easy=probe)
    env = ChainMDP(length=LENGTH, max_steps=5 * LENGTH)
    trainer = _MasterOfAll()
    result = run_curriculum(env, trainer, cfg, record_states=True)
    assert result.status == 'done'
    sources = [p.source for p in result.phases]
    assert result.phases[1].extension.status == 'easy'
    if probe:  # the first easy extension asks the task start, which is mastered: P_task is the next phase
        assert sources == ['goal', 'task'] and result.phases[-1].states == [0] and 0 in trainer.rates_asked
    else:      # easy phases move outward (farthest from P_i first) until one holds the start
        assert 'task' not in sources and len(sources) > 2 and 0 in result.phases[-1].states


# --- issue 17: seeds, exact thresholds in the loop

def _short_run(config_seed, trainer_seed=0):
    """Three phases on the toy chain; the trainer's own seed held fixed, so only TRLConfig.seed varies."""
    cfg = TRLConfig(variant='plain', phase_size=8, max_walk_steps=8, seed=config_seed, max_phases=3)
    env = ChainMDP(length=LENGTH, max_steps=5 * LENGTH)
    trainer = TabularQTrainer(env, cfg, seed=trainer_seed, max_episodes_per_phase=200)
    result = run_curriculum(env, trainer, cfg, record_states=True)
    return [(p.source, p.step_size, p.iterations, p.states) for p in result.phases]


def test_the_config_seed_drives_the_curriculum():
    # catches an ignored seed (a fixed or unseeded rng in run_curriculum): same seed, same phases; another
    # seed (same trainer), other start sets
    a, b, c = _short_run(1), _short_run(1), _short_run(2)
    assert a == b
    assert [s for *_, s in a] != [s for *_, s in c]


def test_meets_is_strict_at_the_task_match_threshold():
    at_09 = 0.3245928459745012  # k([at_09], [0]) == 0.9 exactly
    cfg = TRLConfig()
    assert not meets(np.array([[at_09]]), np.array([[0.0]]), cfg)
    assert meets(np.array([[at_09 - 1e-9]]), np.array([[0.0]]), cfg)


class _MastersUpTo(_MasterOfAll):
    """Every candidate too easy (rate 1); the task start's SuccessRate is `task_rate`."""

    def __init__(self, task_rate):
        super().__init__()
        self.task_rate = task_rate

    def success_rate(self, state, rollouts):
        self.rates_asked.append(state)
        return self.task_rate if state == 0 else 1.0


@pytest.mark.parametrize('task_rate,ends_on_task', [(0.9, True), (0.8, False)])
def test_the_task_start_probe_accepts_a_rate_of_exactly_beta(task_rate, ends_on_task):
    # documented (TRLConfig.probe_task_start_when_easy): P_task is next when its SuccessRate >= beta
    cfg = TRLConfig(variant='plain', phase_size=4, max_walk_steps=4, max_phases=40, seed=0)
    trainer = _MastersUpTo(task_rate)
    result = run_curriculum(ChainMDP(length=LENGTH, max_steps=5 * LENGTH), trainer, cfg, record_states=True)
    assert result.status == 'done'
    assert ([p.source for p in result.phases] == ['goal', 'task']) == ends_on_task


def test_keyframe_jumps_are_still_counted_after_the_keyframes_are_turned_off():
    """~/set_keyframes with an empty set turns keyframes off from the next phase on: the jumps made before
    stay in the count (they were dropped with the scheme object)."""
    calls = []

    def updates():
        calls.append(1)
        return [] if len(calls) == 2 else None  # off just after the first jump
    cfg = TRLConfig(variant='plain', phase_size=8, max_walk_steps=8, seed=0, max_phases=60)
    env = ChainMDP(length=LENGTH, max_steps=5 * LENGTH)
    trainer = TabularQTrainer(env, cfg, seed=0, max_episodes_per_phase=500)
    result = run_curriculum(env, trainer, cfg, keyframes=[12], keyframe_updates=updates)
    jumped = [p.source for p in result.phases].count('keyframe')
    assert result.status == 'done' and jumped == 1 and result.keyframe_jumps == 1


def test_a_resumed_run_names_the_phase_it_ended_with_counting_the_earlier_ones():
    cfg = TRLConfig(variant='plain', phase_size=8, max_walk_steps=8, seed=0, max_phases=60)
    env = ChainMDP(length=LENGTH, max_steps=5 * LENGTH)
    trainer = TabularQTrainer(env, cfg, seed=0, max_episodes_per_phase=500)
    points = []
    run_curriculum(env, trainer, cfg, on_checkpoint=points.append)
    point = points[2]
    resumed = run_curriculum(env, trainer, cfg, resume=point)
    assert resumed.status == 'done'
    assert resumed.message == f'P_{point.phases_done + len(resumed.phases)} meets P_task'


def test_a_stop_during_an_extension_resumes_it_with_the_candidates_it_had_measured(monkeypatch):
    """The resume point carries the extension under way (saved every EXTENSION_SAVE_S; 0 here: every candidate):
    a stop after some candidates and a resume from the last point measure only the rest, and the counts and the
    accepted starts carry on. A point made for another x_i (another N_i) begins the extension again."""
    import trl_learning.trl_loop as loop
    monkeypatch.setattr(loop, 'EXTENSION_SAVE_S', 0.0)
    cfg = TRLConfig(variant='plain', phase_size=8, max_walk_steps=8, seed=0, max_phases=60)
    env = ChainMDP(length=LENGTH, max_steps=5 * LENGTH)

    class Stop(Exception):
        pass

    class StopsMidExtension(TabularQTrainer):
        measured = 0
        stop_after = None

        def success_rate(self, state, rollouts):
            if self.stop_after is not None and self.measured >= self.stop_after:
                raise Stop
            self.measured += 1
            return super().success_rate(state, rollouts)
    trainer = StopsMidExtension(env, cfg, seed=0, max_episodes_per_phase=500)
    trainer.stop_after = 5
    points = []
    with pytest.raises(Stop):
        run_curriculum(env, trainer, cfg, on_checkpoint=points.append)
    saved = points[-1].extension
    assert saved is not None and saved.candidates == 5 and points[-1].phases_done == 1
    assert saved.too_hard + saved.too_easy + len(saved.new_states) == 5
    before = list(saved.new_states)

    def resume(point):
        trainer.stop_after, trainer.measured = None, 0
        records, calls = [], []

        def on_phase(record):
            records.append(record)
            calls.append(trainer.measured)
        result = run_curriculum(env, trainer, cfg, resume=point, on_phase=on_phase, record_states=True)
        assert result.status == 'done'
        return records[0], calls[0]
    first, calls = resume(points[-1])
    assert first.extension.candidates == 5 + calls  # the 5 before the stop count; only the rest were measured
    if first.extension.status in ('full', 'partial'):
        assert set(before) <= set(first.states)  # what it had accepted is in the phase it made
    assert points[-1].extension.candidates == 5  # the resume point itself is left as it was
    # a point with other earlier N: Eq. 4 gives another x_i, so the saved extension is not this one's: begin again
    other = dataclasses.replace(points[-1], earlier_n=[points[-1].n_i + 1000])
    first, calls = resume(other)
    assert first.extension.candidates == calls


def test_the_loop_hands_each_extension_the_walk_length_the_previous_one_ended_with(monkeypatch):
    """TRLConfig.extension_walk 'carry' needs the previous extension's final walk: the loop passes it on (0
    before the first)."""
    from trl_learning.phase_administrator import PhaseAdministrator
    seen, real = [], PhaseAdministrator.extend

    def extend(self, *args, **kwargs):
        seen.append(kwargs.get('previous_walk', args[8] if len(args) > 8 else 0))  # phase ... previous_walk
        ext = real(self, *args, **kwargs)
        seen.append(ext.final_step_size)
        return ext
    monkeypatch.setattr(PhaseAdministrator, 'extend', extend)
    result, _ = _run('plain', extension_walk='carry')
    assert result.status == 'done' and len(seen) >= 4
    assert seen[0] == 0 and seen[2::2] == seen[1:-1:2]  # each passed the one before's final walk


def test_previous_phase_replay_adds_the_last_mastered_phases_states_and_keeps_no_history():
    """TRLConfig.previous_phase_replay = 0.5: P_i trains from its own K states and K more drawn from P_{i-1}'s
    (a retry of P_i from P_{i-1}'s as well); the curriculum keeps no history beyond that one phase."""
    given = []

    class Recording(TabularQTrainer):
        def train_phase(self, start_states, hint_fn, threshold):
            given.append(list(start_states))
            return super().train_phase(start_states, hint_fn, threshold)

    cfg = TRLConfig(variant='trl', phase_size=8, max_walk_steps=8, seed=0, max_phases=60, previous_phase_replay=0.5)
    env = ChainMDP(length=LENGTH, max_steps=5 * LENGTH)
    result = run_curriculum(env, Recording(env, cfg, seed=0, max_episodes_per_phase=500), cfg,
                            tendency=TendencyClassifier((LENGTH,), epochs=3, seed=0), record_states=True)
    assert result.status == 'done', result.message
    phases = result.phases
    assert given[0] == list(phases[0].states) and phases[0].training_starts == phases[0].size
    previous = phases[0]
    for record, starts in zip(phases[1:], given[1:]):
        own, replayed = starts[:record.size], starts[record.size:]
        assert own == list(record.states) and len(replayed) == record.size == record.training_starts - record.size
        assert set(replayed) <= set(previous.states) and record.history_size == 0
        if record.source != 'retry':
            previous = record
    assert TRLConfig(previous_phase_replay=0.0).validate() and len(given) == len(phases)
    with pytest.raises(ValueError, match=r'previous_phase_replay .*in \[0, 1\)'):
        TRLConfig(previous_phase_replay=1.0).validate()
