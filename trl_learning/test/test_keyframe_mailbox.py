"""Keyframes sent while the curriculum runs (trl_learning.keyframe_mailbox), without ROS: refusals name the
problem and keep nothing; accepted keyframes wait for the loop's next phase, taken once."""
import pytest

from trl_learning.keyframe_mailbox import KeyframeMailbox


class Env:
    def start_like(self, key, template, what):
        if key == 'bad':
            raise ValueError(f'{what}: not a state of this task')
        return (template, key)


class Driver:
    def __init__(self):
        self.tried = []

    def try_states(self, states, link):
        self.tried.append(list(states))
        if any(s[1] == 'refused' for s in states):
            raise ValueError('keyframe 1: the driver refuses it: joint out of range')


def test_keyframes_are_checked_when_they_come_and_taken_once():
    box, driver = KeyframeMailbox(max_keyframes=3), Driver()
    with pytest.raises(ValueError, match='the driver has not answered yet'):
        box.submit(['a'], [], link=None)
    box.open(Env(), 'T', driver)
    with pytest.raises(ValueError, match='2 names for 1 keyframes'):
        box.submit(['a'], ['x', 'y'], None)
    with pytest.raises(ValueError, match=r'4 keyframes: at most 3 \(parameter max_keyframes\)'):
        box.submit(['a'] * 4, [], None)
    with pytest.raises(ValueError, match='keyframe 1: not a state of this task'):
        box.submit(['a', 'bad'], [], None)
    with pytest.raises(ValueError, match='the driver refuses it'):
        box.submit(['a', 'refused'], [], None)
    assert box.take() is None  # nothing refused was kept
    assert box.submit(['a', 'b'], ['one', 'two'], None) == '2 keyframes, used from the next phase on'
    assert driver.tried[-1] == [('T', 'a'), ('T', 'b')]  # each placed on the driver before it was accepted
    assert box.submit(['c'], [], None) == '1 keyframes, used from the next phase on'  # replaces the untaken set
    assert box.take() == [('T', 'c')] and box.take() is None
    assert box.submit([], [], None) == 'keyframes off' and box.take() == []
