"""What an A3C worker process of policy_node uses to reach the other nodes: only trl_msgs services.

Each worker process opens one rclpy context and one node (`WorkerLink`) and, through it:
- steps its own sim node (or robot driver): `SimServiceEnv` is the `env` of trl_learning.a3c (reset_to / step);
- asks the curriculum node for start states: `CurriculumStartSource` (SampleStart);
- fetches tendency hints once per rollout: `ServiceHints` (EvaluateTendency), inside the hybrid reward;
- reports each episode: `OutcomeHook` (ReportOutcome to the curriculum, SubmitEpisodes to the tendency node).
All calls use call_async + spin_once (about 0.35 ms a call here; spin_until_future_complete costs 6-19 ms).
Objects handed to A3C.train are small picklable descriptions; the link is opened in the worker process.
"""
import dataclasses
import random
import time
from typing import Dict, List, Optional

import numpy as np

from trl_learning.a3c import EpisodeHook, EpisodeOutcome
from trl_common.task_types import Step


@dataclasses.dataclass
class Endpoints:
    """Where a worker finds the other nodes (fully qualified service prefixes)."""
    sim_node_format: str = '/trl/worker{worker}/sim_node'
    curriculum: str = '/trl/curriculum_node'   # '' = no curriculum: every episode starts at the task start
    tendency: str = '/trl/tendency_node'       # '' = no tendency hints, no submitted episodes
    submit_episodes: bool = True               # hand labelled episodes to the tendency node (variant trl)
    timeout_s: float = 30.0                    # a call with no answer to any attempt in this time: its node is
                                               # gone, the error names it
    retry_after_s: float = 1.0                 # an attempt without a reply after this long is sent again (same
                                               # request_id); each further wait doubles, up to timeout_s in all
    sample_retry_s: float = 0.05               # wait between SampleStart calls while there is no start


class ServiceError(RuntimeError):
    pass


def new_request_id() -> int:
    """A fresh idempotency key (trl_msgs request_id): 63 random bits, never 0."""
    return random.getrandbits(63) | 1


@dataclasses.dataclass
class _Attempt:
    """A call in flight: what to send again if its reply does not come."""
    name: str
    client: object
    request: object
    future: object
    deadline: float        # the whole call's: past it, the peer is gone
    retry_at: float        # this attempt's: past it, send again
    wait: float            # this attempt's wait, doubled for the next
    attempts: int = 1


class WorkerLink:
    """One rclpy context + node + executor per worker process, and typed clients on it.

    Every call survives a lost or late reply (ros2/rmw#372): an attempt without an answer after retry_after_s is
    sent again with the same request_id (servers answer a repeated id from their ReplyCache, so nothing is done
    twice), each wait twice the last, until timeout_s in all; only then is the peer taken for gone
    (ServiceError naming the service). `retries` counts the attempts sent again."""

    def __init__(self, worker_id: int, endpoints: Endpoints, node_name: str = ''):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions
        self.worker_id, self.endpoints = worker_id, endpoints
        self.context = rclpy.Context()
        # the worker ignores Ctrl-C: its parent, the policy node, decides when it stops
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(node_name or f'policy_worker{worker_id}', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.clients: Dict[str, object] = {}
        self.ready = set()  # services seen ready once
        self.phase_of: Dict[int, int] = {}  # start_id -> phase_index of the ticket (for ReportOutcome)
        self.pending: List[_Attempt] = []   # calls sent without waiting (see send)
        self.refused = 0    # answers with success = false to those calls (stale outcomes, mostly)
        self.retries = 0    # attempts sent again after a reply did not come

    def client(self, srv_type, name: str):
        if name not in self.clients:
            self.clients[name] = self.node.create_client(srv_type, name)
        return self.clients[name]

    def _wait_ready(self, client, name: str, deadline: float) -> None:
        # the graph is asked once per client, not on every step: a server that goes away later shows as a timeout
        while name not in self.ready and not client.service_is_ready():
            if time.monotonic() > deadline:
                raise ServiceError(f'{name}: no such service after {self.endpoints.timeout_s} s (is the node up?)')
            self.executor.spin_once(timeout_sec=0.05)
        self.ready.add(name)

    def _start(self, srv_type, name: str, request) -> _Attempt:
        client = self.client(srv_type, name)
        now = time.monotonic()
        deadline = now + self.endpoints.timeout_s
        self._wait_ready(client, name, deadline)
        if hasattr(request, 'request_id'):
            request.request_id = new_request_id()
        wait = self.endpoints.retry_after_s
        now = time.monotonic()
        return _Attempt(name, client, request, client.call_async(request), deadline, min(now + wait, deadline),
                        wait)

    def _check(self, a: _Attempt, now: float) -> None:
        """An attempt past its wait: send it again, or give up past the call's deadline."""
        if now < a.retry_at:
            return
        a.client.remove_pending_request(a.future)  # a reply to the old attempt, should it still come, is dropped
        if now >= a.deadline:
            raise ServiceError(f'{a.name}: no answer to {a.attempts} attempts within {self.endpoints.timeout_s} s '
                               f'(is its node alive?)')
        a.wait *= 2
        a.retry_at = min(now + a.wait, a.deadline)
        a.attempts += 1
        self.retries += 1
        self.node.get_logger().warning(f'{a.name}: no reply, sent again (attempt {a.attempts}, '
                                       f'{self.retries} retries on this link)')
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
            if a.future.done():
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

    def call(self, srv_type, name: str, request):
        a = self._start(srv_type, name, request)
        while not a.future.done():
            self.executor.spin_once(timeout_sec=0.05)
            if not a.future.done():
                self._check(a, time.monotonic())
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
        deadline = time.monotonic() + self.endpoints.timeout_s
        while not client.server_is_ready():
            if time.monotonic() > deadline:
                raise ServiceError(f'{name}: no such action server after {self.endpoints.timeout_s} s '
                                   f'(is the node up?)')
            self.executor.spin_once(timeout_sec=0.05)
        wait = self.endpoints.retry_after_s
        while True:
            sent = client.send_goal_async(goal, feedback_callback=on_feedback)
            retry_at = min(time.monotonic() + wait, deadline)
            while not sent.done() and time.monotonic() < retry_at:
                self.executor.spin_once(timeout_sec=0.05)
            if sent.done():
                break
            if time.monotonic() > deadline:
                raise ServiceError(f'{name}: goal not acknowledged within {self.endpoints.timeout_s} s')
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
            if gone_since is not None and now - gone_since > self.endpoints.timeout_s:
                raise ServiceError(f'{name}: the action server is gone (its node died?) while the goal ran')
            ended_since = (ended_since or now) if handle.status in ended else None
            if ended_since is not None and now - ended_since > self.endpoints.retry_after_s and not result.done():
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


_LINK: Optional[WorkerLink] = None


def link(worker_id: Optional[int] = None, endpoints: Optional[Endpoints] = None) -> WorkerLink:
    """This process's link (opened by the env factory, the first thing a worker makes)."""
    global _LINK
    if _LINK is None:
        if worker_id is None or endpoints is None:
            raise RuntimeError('trl_learning.ros.workers: no link yet in this process; the env factory opens it')
        _LINK = WorkerLink(worker_id, endpoints)
    return _LINK


class SimServiceEnv:
    """A sim node (or a robot driver) as the A3C worker's environment."""

    def __init__(self, worker_link: WorkerLink):
        from trl_msgs.srv import Reset, SetState
        from trl_msgs.srv import Step as StepSrv
        self.link = worker_link
        self.prefix = worker_link.endpoints.sim_node_format.format(worker=worker_link.worker_id)
        self.Reset, self.SetState, self.StepSrv = Reset, SetState, StepSrv
        self.request = StepSrv.Request()  # reused: the hot path builds no request per step

    def _checked(self, response, what):
        if not response.success:
            raise ServiceError(f'{self.prefix}/{what}: {response.message}')
        return response

    @staticmethod
    def _image(observation):
        from trl_common.ros.convert import image_from_msg
        return image_from_msg(observation.image)

    def reset_to(self, start) -> np.ndarray:
        """`start`: None (task start) or a trl_msgs/TaskState from the curriculum."""
        if start is None:
            response = self.link.call(self.Reset, f'{self.prefix}/reset', self.Reset.Request())
        else:
            response = self.link.call(self.SetState, f'{self.prefix}/set_state', self.SetState.Request(state=start))
        return self._image(self._checked(response, 'reset' if start is None else 'set_state').observation)

    def step(self, action: int) -> Step:
        self.request.action.discrete = int(action)
        r = self._checked(self.link.call(self.StepSrv, f'{self.prefix}/step', self.request), 'step')
        terms = dict(zip(r.reward.names, r.reward.values)) or {'task': r.reward.total}
        return Step(self._image(r.observation), terms, bool(r.terminated), bool(r.truncated))


@dataclasses.dataclass
class SimEnvFactory:
    endpoints: Endpoints

    def __call__(self, worker_id: int) -> SimServiceEnv:
        return SimServiceEnv(link(worker_id, self.endpoints))


@dataclasses.dataclass
class CurriculumStartSource:
    """Start states from the curriculum node; (0, None) = the task start when there is no curriculum."""
    endpoints: Endpoints

    def sample(self, rng):
        if not self.endpoints.curriculum:
            return 0, None
        from trl_msgs.srv import SampleStart
        worker_link = link()
        request = SampleStart.Request(worker_id=str(worker_link.worker_id))
        while True:  # no start yet (before phase 1) or the curriculum failed: wait, keep asking
            r = worker_link.call(SampleStart, f'{self.endpoints.curriculum}/sample_start', request)
            if r.success:
                worker_link.phase_of[int(r.start_id)] = int(r.phase_index)
                return int(r.start_id), r.state
            time.sleep(self.endpoints.sample_retry_s)


class ServiceHints:
    """hint_fn for trl_learning.hybrid_reward: one EvaluateTendency call for a whole rollout."""

    def __init__(self, endpoints: Endpoints, encoding: str):
        from trl_msgs.srv import EvaluateTendency
        self.name, self.encoding, self.srv = f'{endpoints.tendency}/evaluate', encoding, EvaluateTendency

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        from trl_common.ros.convert import observation_msg
        request = self.srv.Request(observations=[observation_msg(o, self.encoding) for o in observations])
        r = link().call(self.srv, self.name, request)
        if not r.success:
            raise ServiceError(f'{self.name}: {r.message}')
        return np.asarray(r.hints, dtype=np.float64)


@dataclasses.dataclass
class ShaperFactory:
    """A HybridReward per worker; hints from the tendency node when the variant uses them."""
    endpoints: Endpoints
    trl_config: object
    max_episode_steps: int
    encoding: str               # the image encoding on the wire (mono8, rgb8, 32FC1)
    observation_encoding: str   # what the network and the revisit kernel see (networks.encode_observation)

    def __call__(self):
        from trl_learning.hybrid_reward import HybridReward
        hints = ServiceHints(self.endpoints, self.encoding) if self.trl_config.uses_tendency else None
        return HybridReward(self.trl_config, self.max_episode_steps, hints, self.observation_encoding)


class OutcomeHook(EpisodeHook):
    """ReportOutcome for episodes from a curriculum start; SubmitEpisodes (labelled) to the tendency node.
    Stale answers (the phase moved on while the episode ran) are expected and only counted (link.refused)."""

    def __init__(self, endpoints: Endpoints, encoding: str):
        self.endpoints, self.encoding = endpoints, encoding
        self.needs_observations = bool(endpoints.tendency and endpoints.submit_episodes and endpoints.curriculum)

    def on_episode(self, outcome: EpisodeOutcome, observations) -> None:
        if not self.endpoints.curriculum or outcome.start_id == 0:
            return
        from trl_msgs.msg import LabelledEpisode
        from trl_msgs.srv import ReportOutcome, SubmitEpisodes
        from trl_common.ros.convert import observation_msg
        worker_link = link()
        phase = worker_link.phase_of.pop(outcome.start_id, 0)
        outcome.phase_index = phase  # travels with the outcome to the policy node's statistics
        # neither answer changes what the worker does next: send both without waiting
        worker_link.send(ReportOutcome, f'{self.endpoints.curriculum}/report_outcome',
                         ReportOutcome.Request(start_id=outcome.start_id, phase_index=phase,
                                               success=outcome.success, steps=outcome.steps))
        if self.needs_observations and observations:
            episode = LabelledEpisode(phase_index=phase, start_id=outcome.start_id, success=outcome.success,
                                      observations=[observation_msg(o, self.encoding) for o in observations])
            worker_link.send(SubmitEpisodes, f'{self.endpoints.tendency}/submit',
                             SubmitEpisodes.Request(episodes=[episode]))


@dataclasses.dataclass
class HookFactory:
    endpoints: Endpoints
    encoding: str

    def __call__(self, worker_id: int) -> OutcomeHook:
        return OutcomeHook(self.endpoints, self.encoding)
