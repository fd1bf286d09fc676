"""The four services every driver serves (trl_msgs Reset / SetState / Step / GetState), as one client.

sim_node serves them; so must a robot driver that replaces it (docs/node_graph.md, the driver contract). The
learner's workers (trl_learning.ros.workers.SimServiceEnv) and the curriculum's state driver
(trl_learning.ros.state_driver) reach a driver only through this class, so what a driver has to offer is written
in one place. Calls go through a ServiceLink (retries with request ids); an answer with success = false is a
`DriverRefused` naming the service and quoting the driver's reason. Each service has its own deadline
(trl_common.driver_timeouts: a robot's set_state takes seconds). `step_async` / `step_wait` split a step in
two (SB3 VecEnv's names), so a process stepping several drivers sends all their steps before it waits for any.
"""
from typing import Optional

from trl_common.driver_timeouts import DriverTimeouts
from trl_common.ros.service_link import ServiceLink


class DriverRefused(ValueError):
    """The driver answered success = false: a state or action it does not accept (the caller's problem; a
    driver that does not answer at all is a ServiceError)."""


class DriverClient:
    """`timeouts`: each service's deadline (None: the link's timeout_s for all)."""

    def __init__(self, link: ServiceLink, prefix: str, timeouts: Optional[DriverTimeouts] = None):
        from trl_msgs.srv import GetState, Reset, SetState, Step
        self.link, self.prefix, self.timeouts = link, prefix.rstrip('/'), timeouts
        if not self.prefix.startswith('/'):
            raise ValueError(f"driver prefix '{prefix}': must be a fully qualified name (/ns/node)")
        self.Reset, self.SetState, self.Step, self.GetState = Reset, SetState, Step, GetState
        # reused: the hot path builds no request per step. One step in flight at a time (a retry sends this very
        # object again), so step_async refuses a second one before its step_wait
        self._step = Step.Request()
        self._in_flight = None  # (link, handle) of the step sent by step_async

    def _timeout(self, name: str) -> Optional[float]:
        return None if self.timeouts is None else self.timeouts.of(name)

    def _call(self, srv, name: str, request, link=None):
        self._idle(name)
        return self._answer(name, (link or self.link).call(srv, f'{self.prefix}/{name}', request,
                                                           self._timeout(name)))

    def _answer(self, name: str, response):
        if not response.success:
            raise DriverRefused(f'{self.prefix}/{name} refused: {response.message}')
        return response

    def _idle(self, name: str) -> None:
        if self._in_flight is not None:
            raise RuntimeError(f'{self.prefix}/{name}: called while a step is in flight (step_wait first)')

    def reset(self, link=None, seed: Optional[int] = None):
        """Reset to the task start (`seed`: the driver reseeds its generator first). The response: observation,
        state."""
        request = self.Reset.Request() if seed is None else self.Reset.Request(use_seed=True, seed=int(seed))
        return self._call(self.Reset, 'reset', request, link)

    def set_state(self, state_msg, link=None):
        """Put the driver in `state_msg` (a trl_msgs/TaskState). The response: observation."""
        return self._call(self.SetState, 'set_state', self.SetState.Request(state=state_msg), link)

    def step(self, action: int, link=None):
        """One discrete action. The response: observation, reward terms, terminated, truncated."""
        self._idle('step')  # before the shared request changes
        self._step.action.discrete = int(action)
        return self._call(self.Step, 'step', self._step, link)

    def step_async(self, action: int, link=None) -> None:
        """Send one discrete action and return at once; `step_wait` takes the answer. Other calls on the link
        (other drivers' steps) may go meanwhile; this driver takes no other call until then."""
        self._idle('step')
        self._step.action.discrete = int(action)
        link = link or self.link
        self._in_flight = (link, link.start(self.Step, f'{self.prefix}/step', self._step, self._timeout('step')))

    def step_wait(self):
        """The answer to the step of `step_async` (as `step`'s: DriverRefused, or ServiceError after the link's
        timeout_s, naming this driver's step service)."""
        if self._in_flight is None:
            raise RuntimeError(f'{self.prefix}/step: step_wait without a step_async')
        (link, handle), self._in_flight = self._in_flight, None
        return self._answer('step', link.wait(handle))

    def get_state(self, link=None):
        """The driver's current state. The response: state."""
        return self._call(self.GetState, 'get_state', self.GetState.Request(), link)


class BatchStepper:
    """A multi-environment driver's `<node>/step_batch` (trl_msgs/StepBatch: a sim_node with -p envs:=E > 1),
    shared by the lanes that step its environments: one call per round instead of one per environment.

    `put(env, action)` records a lane's action; the first `take(env)` of a round sends one StepBatch for every
    environment with an action recorded (those not put this round, e.g. lanes whose episode ended, are not
    stepped) and hands each its trl_msgs/StepResult; the other lanes' `take` return theirs. A refused batch is a
    DriverRefused naming the service and quoting the driver; no answer within the link's timeout_s is a
    ServiceError naming it (ServiceLink), raised by the `take` of every lane of that round. Retries keep the
    request_id (ServiceLink), so the driver's reply cache never steps a batch twice."""

    def __init__(self, link: ServiceLink, node_prefix: str, timeout_s: Optional[float] = None):
        from trl_msgs.msg import Action
        from trl_msgs.srv import StepBatch
        self.link, self.name, self.timeout_s = link, f'{node_prefix.rstrip("/")}/step_batch', timeout_s
        self.StepBatch, self.Action = StepBatch, Action
        self._pending = {}  # env -> action, in the order put
        self._done = {}     # env -> its StepResult, or the exception of its round
        self.calls = 0      # batches sent (each one round trip)

    def busy(self, env: int) -> bool:
        return env in self._pending or env in self._done

    def put(self, env: int, action: int) -> None:
        if self.busy(env):
            raise RuntimeError(f'{self.name}: env {env} stepped again before its step was taken')
        self._pending[env] = int(action)

    def take(self, env: int):
        if env not in self._done:
            if env not in self._pending:
                raise RuntimeError(f'{self.name}: env {env}: no step to take (put first)')
            self._flush()
        result = self._done.pop(env)
        if isinstance(result, BaseException):
            raise result
        return result

    def _flush(self) -> None:
        pending, self._pending = self._pending, {}
        request = self.StepBatch.Request(envs=list(pending),
                                         actions=[self.Action(discrete=a) for a in pending.values()])
        self.calls += 1
        try:
            response = self.link.call(self.StepBatch, self.name, request, self.timeout_s)
            if not response.success:
                raise DriverRefused(f'{self.name} refused: {response.message}')
            if len(response.results) != len(pending):
                raise DriverRefused(f'{self.name}: {len(response.results)} results for {len(pending)} envs')
        except Exception as exc:  # noqa: B902 (every lane of the round hears of it, in its own take)
            self._done.update({env: exc for env in pending})
            return
        self._done.update(zip(pending, response.results))
