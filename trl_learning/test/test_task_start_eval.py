"""Evaluation from the task start (trl_learning.task_start_eval): scripted policies whose success rate is known,
the curve's marks and file, and A3C's worker 0 evaluating at the marks while the workers train."""
import numpy as np
import pytest

from trl_common.task_types import Step
from trl_learning.a3c import A3C, A3CConfig
from trl_learning.task_start_eval import (CURVE_FIELDS, EpisodePolicy, TaskStartCurve, evaluate_policy, read_curve,
                                          steps_to_reach)


class Corridor:
    """The task start is cell 0 of a corridor of `length` cells; action 1 moves right, 0 left (not below 0).
    Reaching the last cell terminates with reward 1; after `limit` steps the episode is truncated. A start
    other than None is refused: evaluation starts at the task start only."""

    def __init__(self, length=4, limit=10, start_reward=0.0):
        self.length, self.limit, self.pos, self.t = length, limit, 0, 0
        self.resets = 0

    def reset_to(self, start):
        assert start is None, 'evaluation must start from the task start'
        self.pos, self.t = 0, 0
        self.resets += 1
        return self.observe()

    def observe(self):
        obs = np.zeros((9, 9), np.float32)  # a 'depth' image the maze network takes: the position in row 0
        obs[0, self.pos] = 1.0
        return obs

    def step(self, action):
        self.pos = max(0, self.pos + (1 if action == 1 else -1))
        self.t += 1
        done = self.pos == self.length - 1
        return Step(self.observe(), {'task': 1.0 if done else 0.0}, done, not done and self.t >= self.limit)


class EveryKthFails(EpisodePolicy):
    """Walks right, except in every k-th episode (the 1st, the (k+1)-th ...), where it walks left: a success rate
    of exactly 1 - 1/k over a multiple of k episodes."""

    def __init__(self, k):
        self.k, self.episode = k, -1

    def begin(self):
        self.episode += 1

    def act(self, observation):
        return 0 if self.episode % self.k == 0 else 1


def test_a_scripted_policy_gets_its_known_success_rate_and_step_counts():
    env = Corridor(length=4, limit=10)
    r = evaluate_policy(env, EveryKthFails(4), 20)
    assert np.isnan(r.pop('mean_progress'))  # no progress measure given
    assert r == {'episodes': 20, 'successes': 15, 'success_rate': 0.75,
                 'mean_steps': (15 * 3 + 5 * 10) / 20}  # 3 steps to the end, 10 to the truncation
    assert env.resets == 20
    assert evaluate_policy(Corridor(), EveryKthFails(1), 6)['success_rate'] == 0.0


def test_progress_is_asked_at_each_episodes_end_and_averaged():
    """The completion degree's path: progress() after every episode (here the corridor's position over its
    length: 1 at the end, 0.7 where a 10-step truncation leaves it), a None answer left out."""
    env = Corridor(length=4, limit=10)
    answers = iter([None] + [1.0, 1.0, 1.0, 0.7] * 4 + [1.0, 1.0, 1.0])  # episodes 4, 8, 12, 16 walk left
    r = evaluate_policy(env, EveryKthFails(4), 20, progress=lambda: next(answers))
    assert r['mean_progress'] == pytest.approx((15 * 1.0 + 4 * 0.7) / 19)


def test_a_successful_episode_counts_as_complete_wherever_the_progress_extra_ended():
    """Mario 1-2: past its exit pipe x starts again in the flagpole's area, so the extra says ~0 at the flag."""
    answers = iter([0.02, 0.4] * 5)  # the successes (odd episodes) answer 0.4, the failures 0.02
    r = evaluate_policy(Corridor(), EveryKthFails(2), 10, progress=lambda: next(answers))
    assert r['successes'] == 5 and r['mean_progress'] == pytest.approx((5 * 1.0 + 5 * 0.02) / 10)


def test_a_truncated_episode_or_a_negative_return_is_no_success_and_a_stop_cuts_it_short():
    class NegativeEnd(Corridor):
        def step(self, action):
            s = super().step(action)
            return Step(s.observation, {'task': -1.0 if s.terminated else 0.0}, s.terminated, s.truncated)
    assert evaluate_policy(Corridor(), EveryKthFails(10 ** 6), 5)['successes'] == 4  # episode 0 walks left
    assert evaluate_policy(NegativeEnd(), EveryKthFails(10 ** 6), 5)['successes'] == 0  # terminated, return < 0
    calls = []
    r = evaluate_policy(Corridor(), EveryKthFails(2), 10, should_stop=lambda: calls.append(1) or len(calls) > 3)
    assert r['episodes'] == 3
    with pytest.raises(ValueError, match='episodes = 0'):
        evaluate_policy(Corridor(), EveryKthFails(2), 0)


def test_the_curve_file_marks_and_resume(tmp_path):
    path = tmp_path / 'task_start_eval.csv'
    curve = TaskStartCurve(path, 1000, 5)
    assert curve.next_mark == 1000 and curve.mark_after(1999) == 2000 and curve.mark_after(2000) == 3000
    curve.add(1012, {'episodes': 5, 'successes': 1, 'success_rate': 0.2, 'mean_steps': 30.0})
    curve.add(2050, {'episodes': 5, 'successes': 4, 'success_rate': 0.8, 'mean_steps': 12.5})
    assert curve.next_mark == 3000
    assert path.read_text().splitlines()[0] == ','.join(CURVE_FIELDS)
    with open(path, 'a') as f:
        f.write('1797000000.0,3001,5,')  # a row cut short by a crash
    again = TaskStartCurve(path, 1000, 5)  # a resumed run goes on after its last whole row
    assert [p.env_steps for p in again.points] == [1012, 2050] and again.next_mark == 3000
    again.add(3010, {'episodes': 5, 'successes': 5, 'success_rate': 1.0, 'mean_steps': 9.0})
    assert [p.env_steps for p in read_curve(path)] == [1012, 2050, 3010]
    assert steps_to_reach(read_curve(path), 0.8) == 2050 and steps_to_reach(read_curve(path), 0.81) == 3010
    assert steps_to_reach(read_curve(path)[:1], 0.8) is None and read_curve(tmp_path / 'none.csv') == []
    with pytest.raises(ValueError, match='eval_every_steps = -1'):
        TaskStartCurve(None, -1, 5)
    with pytest.raises(ValueError, match='eval_episodes = 0'):
        TaskStartCurve(None, 100, 0)
    assert not TaskStartCurve(None, 0, 0).on


def test_the_progress_column_round_trips_and_an_older_file_keeps_its_columns(tmp_path):
    path = tmp_path / 'task_start_eval.csv'
    curve = TaskStartCurve(path, 1000, 5)
    curve.add(1000, {'episodes': 5, 'successes': 0, 'success_rate': 0.0, 'mean_steps': 60.0, 'mean_progress': 0.25})
    curve.add(2000, {'episodes': 5, 'successes': 0, 'success_rate': 0.0, 'mean_steps': 60.0})  # none measured
    [a, b] = read_curve(path)
    assert a.mean_progress == 0.25 and np.isnan(b.mean_progress)
    assert path.read_text().splitlines()[2].endswith(',')  # NaN is written as an empty field
    old = tmp_path / 'old.csv'  # a run folder from before the column: a resume appends rows that fit its header
    old.write_text(','.join(CURVE_FIELDS[:-1]) + '\n1797000000.000,1000,5,1,0.2000,30.00\n')
    TaskStartCurve(old, 1000, 5).add(2000, {'episodes': 5, 'successes': 2, 'success_rate': 0.4, 'mean_steps': 20.0,
                                            'mean_progress': 0.5})
    rows = [line.split(',') for line in old.read_text().splitlines()]
    assert {len(r) for r in rows} == {6} and [p.env_steps for p in read_curve(old)] == [1000, 2000]


class CorridorFactory:
    """Picklable env factory of A3C.train: every lane gets a corridor where every action moves right, so every
    episode succeeds in 2 steps whatever the policy does: the evaluations' success rate is known, 1."""

    def __call__(self, lane):
        return _AnyActionSucceeds()


class _AnyActionSucceeds(Corridor):
    def __init__(self):
        super().__init__(length=3, limit=50)

    def reset_to(self, start):
        self.pos, self.t = 0, 0
        return self.observe()

    def step(self, action):
        return super().step(1)  # every action moves right: 2 steps to the end


@pytest.mark.parametrize('envs', [1, 2])
def test_worker_0_evaluates_at_every_mark_while_it_trains(envs):
    # one worker: which worker takes how many steps is the scheduler's (under load a second worker may take them
    # all before worker 0 has started), and only worker 0 evaluates
    a3c = A3C(A3CConfig(workers=1, envs_per_worker=envs, t_max=5, seed=0, network='maze',
                        observation_encoding='depth'), (1, 9, 9), 2)
    curve = TaskStartCurve(None, 200, 4)
    a3c.train(CorridorFactory(), 1000, curve=curve, timeout_s=300)
    a3c.train(CorridorFactory(), 400, curve=curve, timeout_s=300)  # the marks go on across calls
    marks = [p.env_steps // 200 * 200 for p in curve.points]
    assert marks == sorted(set(marks)) and marks[0] == 200 and len(marks) >= 4
    assert all(p.env_steps >= m for p, m in zip(curve.points, marks))
    assert all(p.episodes == 4 and p.success_rate == 1.0 and p.mean_steps == 2.0 for p in curve.points)


class _LaneCorridor(_AnyActionSucceeds):
    """A lane's environment for the drain test: training episodes (start 'train') last 7 steps, evaluation
    episodes (start None) 2; a reset in the middle of an episode, which would cut a training episode short, is
    an error. Evaluation resets are counted in a file per lane (the worker runs in a process of its own)."""

    def __init__(self, path):
        super().__init__()
        self.path, self.in_episode = path, False

    def reset_to(self, start):
        assert not self.in_episode, 'reset in the middle of an episode'
        self.length = 3 if start is None else 8
        if start is None:
            with open(self.path, 'a') as f:
                f.write('e\n')
        self.in_episode = True
        return super().reset_to(None)

    def step(self, action):
        step = super().step(action)
        self.in_episode = not (step.terminated or step.truncated)
        return step


class LaneCorridorFactory:
    def __init__(self, folder):
        self.folder = folder

    def __call__(self, lane):
        return _LaneCorridor(f'{self.folder}/lane{lane}.txt')


def test_a_batched_worker_lets_its_lanes_end_their_episodes_then_evaluates_on_all_of_them(tmp_path):
    """E = 3: at a mark, worker 0's lanes finish their training episodes (none is reset mid-episode: the env
    raises), then the evaluation's episodes run on all three environments, not on lane 0 alone."""
    from trl_learning.a3c import FixedStartSet
    a3c = A3C(A3CConfig(workers=1, envs_per_worker=3, t_max=5, seed=0, network='maze',
                        observation_encoding='depth'), (1, 9, 9), 2)
    curve = TaskStartCurve(None, 100, 6)
    a3c.train(LaneCorridorFactory(str(tmp_path)), 700, start_source=FixedStartSet(['train']), curve=curve,
              timeout_s=300)
    assert len(curve.points) >= 3
    assert all(p.episodes == 6 and p.success_rate == 1.0 and p.mean_steps == 2.0 for p in curve.points)
    evaluations = [len((tmp_path / f'lane{k}.txt').read_text().split()) for k in range(3)]
    assert sum(evaluations) == 6 * len(curve.points) and min(evaluations) > 0, evaluations
