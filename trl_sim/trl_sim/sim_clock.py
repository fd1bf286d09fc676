"""Simulated time of a lock-step sim node (no rclpy), for its /clock topic and its stamps under use_sim_time.

It starts at 0 and advances by the task's control period (`Task.control_period_s`) with every step of the
node's first environment, never with a reset or set_state: a lock-step simulation's time is the steps it took.
(Several environments or several sim nodes of one training would each count their own steps; only one may own
/clock, so `trl train` gives it to worker 0's sim node and the others publish none.)
"""
from typing import Callable, Optional, Tuple


class SimClock:
    def __init__(self, period_s: float, publish: Optional[Callable[[int], None]] = None):
        if not period_s > 0:
            raise ValueError(f'control period {period_s} s: must be > 0')
        self.period_ns, self.ns, self.publish = int(round(period_s * 1e9)), 0, publish

    def tick(self) -> int:
        """One step's worth of simulated time; publishes the new time."""
        self.ns += self.period_ns
        if self.publish is not None:
            self.publish(self.ns)
        return self.ns

    def sec_nanosec(self) -> Tuple[int, int]:
        return divmod(self.ns, 1_000_000_000)
