"""Calling trl services from any process, through a lost reply or a slow peer (ros2/rmw#372): `ServiceLink`.

Every call carries a fresh `request_id` (where the request has one) and is sent again with the same id when its
reply does not come; servers answer a repeated id from their ReplyCache (trl_common.reply_cache), so nothing is
done twice. All calls use call_async + spin_once (about 0.35 ms a call here; spin_until_future_complete costs
6-19 ms). Several calls can be in flight on one link at once (`start` several, then `wait` for each: an A3C
worker stepping E drivers overlaps their E round trips); each keeps its own retries and its own deadline.
"""
import dataclasses
import random
import time
from typing import Dict, List


class ServiceError(RuntimeError):
    pass


def new_request_id() -> int:
    """A fresh idempotency key (trl_msgs request_id): 63 random bits, never 0."""
    return random.getrandbits(63) | 1


@dataclasses.dataclass(eq=False)  # handles compare by identity
class _Attempt:
    """A call in flight: what to send again if its reply does not come (the handle `ServiceLink.start` returns)."""

    name: str
    client: object
    request: object
    future: object
    deadline: float        # the whole call's: past it, the peer is gone
    retry_at: float        # this attempt's: past it, send again
    wait: float            # this attempt's wait, doubled for the next
    timeout: float         # the whole call's time (for the error)
    attempts: int = 1
    # futures of the earlier attempts: a slow peer's answer to the first attempt is as good as one to the last
    # (same request_id), so they are kept until the call is answered
    older: list = dataclasses.field(default_factory=list)

    def done(self) -> bool:
        """An answer to any attempt has come (then `future` is that one, and the others are let go)."""
        if not self.future.done():
            answered = next((f for f in self.older if f.done()), None)
            if answered is None:
                return False
            self.older.append(self.future)
            self.future = answered
        for f in self.older:
            if f is not self.future:
                self.client.remove_pending_request(f)
        self.older = []
        return True


class ServiceLink:
    """One rclpy context + node + executor, and typed clients on it: what a process uses to call trl services
    (an A3C worker, the curriculum's state driver, a driver checker, a test).

    Every call survives a lost or late reply (ros2/rmw#372): an attempt without an answer after retry_after_s is
    sent again with the same request_id (servers answer a repeated id from their ReplyCache, so nothing is done
    twice), each wait twice the last, until timeout_s in all; only then is the peer taken for gone
    (ServiceError naming the service). `retries` counts the attempts sent again."""

    def __init__(self, node_name: str, timeout_s: float = 30.0, retry_after_s: float = 1.0):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions
        if not timeout_s > 0 or not retry_after_s > 0:
            raise ValueError(f'ServiceLink: timeout_s ({timeout_s}) and retry_after_s ({retry_after_s}) must be > 0')
        self.timeout_s, self.retry_after_s = float(timeout_s), float(retry_after_s)
        self.context = rclpy.Context()
        # a link ignores Ctrl-C: the process that owns it decides when it stops
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(node_name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.clients: Dict[str, object] = {}
        self.ready = set()  # services seen ready once
        self.pending: List[_Attempt] = []   # calls sent without waiting (see send)
        self.started: List[_Attempt] = []   # calls started and not waited for yet (see start / wait)
        self.refused = 0    # answers with success = false to those calls (stale outcomes, mostly)
        self.retries = 0    # attempts sent again after a reply did not come

    def client(self, srv_type, name: str):
        if name not in self.clients:
            self.clients[name] = self.node.create_client(srv_type, name)
        return self.clients[name]

    def _wait_ready(self, client, name: str, deadline: float, timeout_s: float) -> None:
        # the graph is asked once per client, not on every step: a server that goes away later shows as a timeout
        while name not in self.ready and not client.service_is_ready():
            if time.monotonic() > deadline:
                raise ServiceError(f'{name}: no such service after {timeout_s} s (is the node up?)')
            self.executor.spin_once(timeout_sec=0.05)
        self.ready.add(name)

    def _start(self, srv_type, name: str, request, timeout_s=None) -> _Attempt:
        client = self.client(srv_type, name)
        timeout_s = self.timeout_s if timeout_s is None else float(timeout_s)
        now = time.monotonic()
        deadline = now + timeout_s
        self._wait_ready(client, name, deadline, timeout_s)
        if hasattr(request, 'request_id'):
            request.request_id = new_request_id()
        wait = self.retry_after_s
        now = time.monotonic()
        return _Attempt(name, client, request, client.call_async(request), deadline, min(now + wait, deadline),
                        wait, timeout_s)

    def _check(self, a: _Attempt, now: float, give_up: bool = True) -> None:
        """An attempt past its wait: send it again, or give up past the call's deadline (`give_up` False: a call
        someone else waits for; it is given up in its own wait, which names its service)."""
        if now < a.retry_at or (now >= a.deadline and not give_up):
            return
        if now >= a.deadline:
            for f in a.older + [a.future]:  # replies that still come are dropped
                a.client.remove_pending_request(f)
            raise ServiceError(f'{a.name}: no answer to {a.attempts} attempts within {a.timeout} s '
                               f'(is its node alive?)')
        a.wait *= 2
        a.retry_at = min(now + a.wait, a.deadline)
        a.attempts += 1
        self.retries += 1
        self.node.get_logger().warning(f'{a.name}: no reply, sent again (attempt {a.attempts}, '
                                       f'{self.retries} retries on this link)')
        a.older.append(a.future)
        a.future = a.client.call_async(a.request)

    def send(self, srv_type, name: str, request) -> None:
        """Call without waiting for the answer (reports whose answer the worker does not need): the answer is
        taken in by the spinning of later calls (and sent again like any call when it does not come). Saves a
        round trip per episode and call."""
        if name not in self.ready:
            self.call(srv_type, name, request)  # first use: wait for the service, then the normal path
            return
        self.pending.append(self._start(srv_type, name, request))
        self._collect()
        self._throttle()

    def _collect(self) -> None:
        still, now = [], time.monotonic()
        for a in self.pending:
            if a.done():
                result = a.future.result()
                self.refused += result is not None and not result.success
            else:
                self._check(a, now)
                still.append(a)
        self.pending = still

    def _throttle(self, most: int = 50) -> None:
        """Back-pressure: with `most` answers outstanding (a peer busy training), wait for them to come down;
        a peer that stops answering altogether is an error after timeout_s, as for call()."""
        while len(self.pending) >= most:
            self.executor.spin_once(timeout_sec=0.05)
            self._collect()

    def call(self, srv_type, name: str, request, timeout_s=None):
        """Send `request` and wait for its answer (sent again with the same request_id while it does not come;
        ServiceError naming the service after `timeout_s`, by default the link's)."""
        return self._wait(self._start(srv_type, name, request, timeout_s))

    def start(self, srv_type, name: str, request, timeout_s=None) -> _Attempt:
        """Send `request` and return at once: a handle for `wait`. Start several calls (to one service or many),
        then wait for each; while the link waits for one, the others' answers are taken in and their unanswered
        attempts sent again, each call on its own schedule and deadline. The request object must not change
        until its call is waited for (a retry sends it again). The first call to a service waits for it to be
        there, as `call` does. `timeout_s`: this call's deadline (by default the link's)."""
        a = self._start(srv_type, name, request, timeout_s)
        self.started.append(a)
        return a

    def wait(self, handle: _Attempt):
        """The answer of a call begun with `start` (ServiceError naming its service when no attempt is answered
        within timeout_s of its start). Handles can be waited for in any order, each once."""
        if handle not in self.started:
            raise ValueError(f'{handle.name}: that call was not started on this link, or was waited for already')
        try:
            return self._wait(handle)
        finally:
            self.started.remove(handle)

    def _wait(self, a: _Attempt):
        while not a.done():
            self.executor.spin_once(timeout_sec=0.05)
            now = time.monotonic()
            for other in self.started:
                if other is not a and not other.done():
                    self._check(other, now, give_up=False)
            if not a.done():
                self._check(a, now)
        if self.pending:
            self._collect()
        return a.future.result()

    def run_action(self, action_type, name: str, goal, on_feedback=None, should_stop=None):
        """Send an action goal and wait for its result with no fixed deadline: as long as the action server is
        up (a long update is normal; a server gone from the graph for timeout_s is an error naming it). A goal
        whose acceptance does not come is sent again (the server must treat a repeated goal as the same work:
        the tendency node keys its updates by phase); a result that does not come after the goal ended is asked
        for again. `should_stop()` (polled) ends the wait with ServiceError."""
        from action_msgs.msg import GoalStatus
        from rclpy.action import ActionClient
        if name not in self.clients:
            self.clients[name] = ActionClient(self.node, action_type, name)
        client = self.clients[name]
        deadline = time.monotonic() + self.timeout_s
        while not client.server_is_ready():
            if time.monotonic() > deadline:
                raise ServiceError(f'{name}: no such action server after {self.timeout_s} s '
                                   f'(is the node up?)')
            self.executor.spin_once(timeout_sec=0.05)
        wait = self.retry_after_s
        while True:
            sent = client.send_goal_async(goal, feedback_callback=on_feedback)
            retry_at = min(time.monotonic() + wait, deadline)
            while not sent.done() and time.monotonic() < retry_at:
                self.executor.spin_once(timeout_sec=0.05)
            if sent.done():
                break
            if time.monotonic() > deadline:
                raise ServiceError(f'{name}: goal not acknowledged within {self.timeout_s} s')
            wait *= 2
            self.retries += 1
            self.node.get_logger().warning(f'{name}: goal not acknowledged, sent again')
        handle = sent.result()
        if not handle.accepted:
            raise ServiceError(f'{name}: goal rejected')
        result = handle.get_result_async()
        gone_since = ended_since = None
        ended = (GoalStatus.STATUS_SUCCEEDED, GoalStatus.STATUS_ABORTED, GoalStatus.STATUS_CANCELED)
        while not result.done():
            self.executor.spin_once(timeout_sec=0.1)
            now = time.monotonic()
            if should_stop is not None and should_stop():
                raise ServiceError(f'{name}: stopped while waiting for the result')
            gone_since = None if client.server_is_ready() else (gone_since or now)
            if gone_since is not None and now - gone_since > self.timeout_s:
                raise ServiceError(f'{name}: the action server is gone (its node died?) while the goal ran')
            ended_since = (ended_since or now) if handle.status in ended else None
            if ended_since is not None and now - ended_since > self.retry_after_s and not result.done():
                self.retries += 1
                ended_since = None
                result = handle.get_result_async()  # the result's reply was lost: ask again
        return result.result().result

    def flush(self, timeout_s: float) -> int:
        """Wait up to timeout_s for the answers of sent calls (before closing); returns how many never came."""
        deadline = time.monotonic() + timeout_s
        while self.pending and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.05)
            try:
                self._collect()
            except ServiceError:
                break
        return len(self.pending)

    def close(self) -> None:
        """Destroy the node before the context: DDS entities left to the garbage collector after shutdown can
        deadlock in Fast DDS's timer teardown."""
        import rclpy
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
