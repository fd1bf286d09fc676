"""How long the learner waits for each of a driver's four services (no rclpy).

A simulator answers in milliseconds; a robot does not: `set_state` drives the arm to a pose and `reset` brings it
home, which takes seconds to tens of seconds. So each service has its own deadline (our defaults: 60 s for the
two that move the robot to a state, 30 s for a step and for get_state), as ROS parameters of the policy and
curriculum nodes (`reset_timeout_s`, `set_state_timeout_s`, `step_timeout_s`, `get_state_timeout_s`). Within
its deadline a call is sent again with the same request_id after `service_retry_s`, each wait doubled
(trl_common.ros.service_link); the driver's reply cache answers a repeat of a call it is still working on once
that call is done, so a slow set_state is never done twice. A sim node's ~/step_batch has the step's deadline.
"""
import dataclasses

SERVICES = ('reset', 'set_state', 'step', 'get_state')


@dataclasses.dataclass(frozen=True)
class DriverTimeouts:
    reset_s: float = 60.0
    set_state_s: float = 60.0
    step_s: float = 30.0
    get_state_s: float = 30.0

    def of(self, service: str) -> float:
        """The deadline of `service` ('reset', 'set_state', 'step', 'get_state' or 'step_batch')."""
        return self.step_s if service == 'step_batch' else getattr(self, f'{service}_s')

    def check(self, retry_s: float, prefix: str = '') -> 'DriverTimeouts':
        """Every deadline > 0 and no shorter than the first retry wait, or ValueError naming the parameter
        (`<prefix><service>_timeout_s`)."""
        for service in SERVICES:
            value = self.of(service)
            if not value >= retry_s > 0:
                raise ValueError(f'parameter {prefix}{service}_timeout_s = {value}: must be >= service_retry_s '
                                 f'({retry_s}) and > 0')
        return self


@dataclasses.dataclass
class DriverTimeoutParameters:
    """The four deadlines as ROS parameters: a base of the typed configs of the nodes that call a driver (the
    policy node's workers, the curriculum's walks)."""

    reset_timeout_s: float = DriverTimeouts.reset_s
    """Seconds a driver's ~/reset may take to answer (any attempt) before the call fails, naming it: a robot
    drives home, so this is long."""
    set_state_timeout_s: float = DriverTimeouts.set_state_s
    """Seconds a driver's ~/set_state may take to answer (any attempt): a robot drives to the state's pose."""
    step_timeout_s: float = DriverTimeouts.step_s
    """Seconds a driver's ~/step (or a sim node's ~/step_batch) may take to answer (any attempt); a worker's step
    that fails ends that episode as truncated (driver_failures)."""
    get_state_timeout_s: float = DriverTimeouts.get_state_s
    """Seconds a driver's ~/get_state may take to answer (any attempt)."""

    def driver_timeouts(self, retry_s: float) -> DriverTimeouts:
        """The deadlines, checked against the first retry wait (ValueError naming the parameter)."""
        return DriverTimeouts(self.reset_timeout_s, self.set_state_timeout_s, self.step_timeout_s,
                              self.get_state_timeout_s).check(retry_s)
