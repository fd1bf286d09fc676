"""Evaluation from the task start on several environments at once (trl_learning.lane_eval): scripted
environments whose outcomes are known whatever the policy does, so the counts are exact."""
import numpy as np
import pytest
import torch

from trl_common.task_types import Step
from trl_learning.lane_eval import evaluate_lanes
from trl_learning.networks import build_network


class Scripted:
    """Ignores the action: its episodes, in turn, last the lengths in `plan` and succeed (terminated, reward 1)
    where `wins` says so, else are truncated. Records every call, so a test sees what was sent before what."""

    def __init__(self, name, plan, wins, calls, progress_value=None):
        self.name, self.plan, self.wins, self.calls = name, plan, wins, calls
        self.episode, self.t, self.in_episode, self.progress_value = -1, 0, False, progress_value

    def reset_to(self, start):
        assert start is None, 'evaluation starts at the task start'
        assert not self.in_episode, f'{self.name}: reset in the middle of an episode'
        self.episode, self.t, self.in_episode = self.episode + 1, 0, True
        return np.zeros((9, 9), np.float32)

    def step_async(self, action):
        self.calls.append(('send', self.name))
        self._action = action

    def step_wait(self):
        self.calls.append(('wait', self.name))
        self.t += 1
        i = self.episode % len(self.plan)
        end = self.t >= self.plan[i]
        win = end and self.wins[i]
        self.in_episode = not end
        return Step(np.zeros((9, 9), np.float32), {'task': 1.0 if win else 0.0}, win, end and not win)

    def progress(self):
        return self.progress_value


def _model():
    torch.manual_seed(0)
    return build_network('maze', (1, 9, 9), 2)


def test_the_episodes_run_side_by_side_and_each_counts_once():
    """7 episodes on 3 environments: a (2 steps, wins), b (3 steps, fails), c (one episode of 20 steps, wins,
    then 2-step wins). Every episode started ends, so c's long first one counts although the others finish
    theirs first; every step's actions are all sent before any answer is awaited."""
    calls = []
    envs = [Scripted('a', [2], [True], calls), Scripted('b', [3], [False], calls),
            Scripted('c', [20, 2], [True, True], calls)]
    r = evaluate_lanes(envs, _model(), 'depth', 7)
    assert np.isnan(r.pop('mean_progress'))
    per_env = [e.episode + 1 for e in envs]
    assert sum(per_env) == 7 and per_env[2] == 1  # c is busy with its 20 steps while a and b run the rest
    successes = per_env[0] + per_env[2]
    assert r == {'episodes': 7, 'successes': successes, 'success_rate': successes / 7,
                 'mean_steps': (2 * per_env[0] + 3 * per_env[1] + 20) / 7}
    assert not any(e.in_episode for e in envs)  # nothing left half-run
    first = calls[:6]
    assert [kind for kind, _ in first] == ['send'] * 3 + ['wait'] * 3


def test_progress_is_asked_at_each_episodes_end_and_a_success_counts_one():
    calls = []
    envs = [Scripted('a', [2], [True], calls, 0.3), Scripted('b', [2], [False], calls, 0.4)]
    r = evaluate_lanes(envs, _model(), 'depth', 4, progress=[envs[0].progress, envs[1].progress])
    assert r['mean_progress'] == pytest.approx((1.0 + 1.0 + 0.4 + 0.4) / 4)


def test_a_stop_ends_it_with_the_episodes_that_ended():
    calls = []
    envs = [Scripted('a', [50], [True], calls), Scripted('b', [2], [True], calls)]
    asked = []

    def stop():
        asked.append(1)
        return len(asked) > 5
    r = evaluate_lanes(envs, _model(), 'depth', 10, should_stop=stop)
    assert r['episodes'] == 2 and r['successes'] == 2  # b's episodes of 2 steps in 5 steps; a's never ended


def test_an_environment_without_step_async_is_stepped_in_turn():
    class Plain:
        def __init__(self):
            self.t, self.resets = 0, 0

        def reset_to(self, start):
            self.t, self.resets = 0, self.resets + 1
            return np.zeros((9, 9), np.float32)

        def step(self, action):
            self.t += 1
            return Step(np.zeros((9, 9), np.float32), {'task': 1.0 if self.t == 3 else 0.0}, self.t == 3, False)
    envs = [Plain(), Plain()]
    r = evaluate_lanes(envs, _model(), 'depth', 4)
    assert r['episodes'] == 4 and r['success_rate'] == 1.0 and r['mean_steps'] == 3.0
    assert [e.resets for e in envs] == [2, 2]


@pytest.mark.parametrize('episodes,envs', [(0, 1), (3, 0)])
def test_nothing_to_evaluate_is_refused(episodes, envs):
    with pytest.raises(ValueError, match='evaluate_lanes: '):
        evaluate_lanes([Scripted('a', [2], [True], [])] * envs, _model(), 'depth', episodes)
