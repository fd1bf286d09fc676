"""What a failed step does, the same under both engines (no rclpy): the episode ends truncated, with the last
observation and no reward, and the run goes on; `limit` failed steps in a row on one driver end the run with the
driver's error (it is taken for down). The node suite's lanes (trl_learning.ros.workers.SimServiceEnv) count a
step their driver refused or did not answer; the embedded engine's (trl_tools.embedded.LocalEnv) a step its task
raised on, which sim_node would have answered as refused."""
from typing import Callable, Optional, Tuple, Type

import numpy as np

from trl_common.task_types import Step


class StepFaults:
    """One lane's failed steps in a row; `take(step)` runs one step through the policy above."""

    def __init__(self, limit: int, warn: Callable[[str], None],
                 failures: Tuple[Type[BaseException], ...] = (Exception,)):
        """`failures`: the errors that are a failed step (their messages name the driver); `warn(line)`: told of
        each failed step the run goes on after."""
        if limit < 1:
            raise ValueError(f'driver_failures = {limit}: must be >= 1')
        self.limit, self.warn, self.failures = int(limit), warn, failures
        self.in_a_row = 0
        self.last_observation: Optional[np.ndarray] = None

    def seen(self, observation) -> None:
        """The observation a reset or set_state gave (what a failed first step ends on)."""
        self.last_observation = observation

    def take(self, step: Callable[[], Step]) -> Step:
        try:
            result = step()
        except self.failures as exc:
            self.in_a_row += 1
            if self.in_a_row >= self.limit or self.last_observation is None:
                raise type(exc)(f'{exc} ({self.in_a_row} failed steps in a row)') from exc
            self.warn(f'{exc}: the episode ends truncated ({self.in_a_row} of {self.limit} failed steps in a row '
                      f'before the run stops)')
            return Step(self.last_observation, {'task': 0.0}, False, True)
        self.in_a_row = 0
        self.last_observation = result.observation
        return result
