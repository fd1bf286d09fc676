"""The failed-step policy both engines share (trl_learning.driver_faults)."""
import numpy as np
import pytest

from trl_common.task_types import Step
from trl_learning.driver_faults import StepFaults


class Refused(Exception):
    pass


def _ok(value):
    return lambda: Step(np.full(2, value), {'task': 1.0}, False, False)


def _refused():
    raise Refused('/d/step refused: emergency stop pressed')


def test_a_failed_step_ends_the_episode_truncated_and_the_limit_in_a_row_ends_the_run():
    warned = []
    faults = StepFaults(3, warned.append, (Refused,))
    faults.seen(np.zeros(2))
    assert faults.take(_ok(1.0)).reward == 1.0
    for n in (1, 2):
        step = faults.take(_refused)
        assert step.truncated and not step.terminated and step.reward == 0.0
        assert np.array_equal(step.observation, np.full(2, 1.0))  # the last observation the lane saw
        assert warned[-1].endswith(f'the episode ends truncated ({n} of 3 failed steps in a row before the run stops)')
    faults.take(_ok(2.0))  # a step that works: the count starts again
    faults.take(_refused)
    faults.take(_refused)
    with pytest.raises(Refused, match=r'emergency stop pressed \(3 failed steps in a row\)'):
        faults.take(_refused)


def test_a_first_step_that_fails_before_any_observation_is_raised_and_other_errors_pass_through():
    with pytest.raises(Refused, match=r'\(1 failed steps in a row\)'):
        StepFaults(3, print, (Refused,)).take(_refused)
    faults = StepFaults(3, print, (Refused,))
    faults.seen(np.zeros(2))
    with pytest.raises(ZeroDivisionError):
        faults.take(lambda: 1 / 0)
    with pytest.raises(ValueError, match='driver_failures = 0'):
        StepFaults(0, print)
