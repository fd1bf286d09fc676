"""What an A3C worker process of policy_node uses to reach the other nodes: only trl_msgs services.

Each worker process opens one rclpy context and one node (`WorkerLink`) and, through it:
- steps its own sim node (or robot driver): `SimServiceEnv` is the `env` of trl_learning.a3c (reset_to / step,
  and step_async / step_wait: a worker with E lanes, a3c.envs_per_worker, sends its E steps before it waits for
  any, so their round trips overlap); lane k of worker w steps the driver `Endpoints.driver(w * E + k)`, and
  the lanes that are environments of one sim node serving ~/step_batch (decided at start by `check_drivers`)
  share one `BatchStepper`: one StepBatch call per worker step for all of them instead of E Step calls;
- asks the curriculum node for start states: `CurriculumStartSource` (SampleStart);
- computes its tendency hints from the tendency node's latched ~/weights: `TopicHints` (hint_source 'weights'),
  or fetches them once per rollout: `ServiceHints` (EvaluateTendency, hint_source 'evaluate');
- reports each episode: `OutcomeSink` (ReportOutcome to the curriculum, SubmitEpisodes to the tendency node).
All calls use call_async + spin_once (about 0.35 ms a call here; spin_until_future_complete costs 6-19 ms).
Objects handed to A3C.train are small picklable descriptions; the link is opened in the worker process.
"""
import dataclasses
import time
from typing import Dict, Optional

import numpy as np

from trl_common.ros.driver_client import BatchStepper
from trl_common.ros.service_link import ServiceError, ServiceLink, new_request_id  # noqa: F401 (re-exported)
from trl_common.task_types import Step, TaskState
from trl_learning.endpoints import Endpoints  # noqa: F401 (re-exported: the workers' endpoints)
from trl_learning.a3c import EpisodeOutcome
from trl_learning.start_tickets import LEARNINGS, TASK_START, EpisodeSink, StartTicket


class WorkerLink(ServiceLink):
    """A worker process's ServiceLink: named after the worker, timeouts from its Endpoints, and the batch
    steppers its lanes share."""

    def __init__(self, worker_id: int, endpoints: Endpoints, node_name: str = ''):
        super().__init__(node_name or f'policy_worker{worker_id}', endpoints.timeout_s, endpoints.retry_after_s)
        self.worker_id, self.endpoints = worker_id, endpoints
        self.steppers: Dict[str, BatchStepper] = {}  # sim node -> the stepper its lanes share

    def stepper(self, node_prefix: str) -> 'BatchStepper':
        if node_prefix not in self.steppers:
            timeouts = self.endpoints.driver_timeouts
            self.steppers[node_prefix] = BatchStepper(self, node_prefix, timeouts and timeouts.of('step_batch'))
        return self.steppers[node_prefix]


_LINK: Optional[WorkerLink] = None


def link(worker_id: Optional[int] = None, endpoints: Optional[Endpoints] = None) -> WorkerLink:
    """This process's link, which the env factory opens (the first thing a worker makes)."""
    global _LINK
    if _LINK is None:
        if worker_id is None or endpoints is None:
            raise RuntimeError('trl_learning.ros.workers: no link yet in this process; the env factory opens it')
        _LINK = WorkerLink(worker_id, endpoints)
    return _LINK


class SimServiceEnv:
    """A sim node (or a robot driver) as the A3C worker's environment, through the driver's four services. One
    per lane, each with its own DriverClient (whose one Step request is reused: one step in flight per env). A
    lane in `Endpoints.step_batch_lanes` steps (step_async / step_wait) through its worker's sim node's
    ~/step_batch, shared with the node's other lanes (`BatchStepper`); its reset and set_state stay its own."""

    def __init__(self, worker_link: WorkerLink, lane: Optional[int] = None):
        from trl_common.ros.driver_client import DriverClient
        from trl_common.ros.driver_client import DriverRefused
        from trl_learning.driver_faults import StepFaults
        self.link = worker_link
        endpoints = worker_link.endpoints
        # a step the driver refused or did not answer ends the episode truncated (Endpoints.driver_failures)
        self.faults = StepFaults(endpoints.driver_failures, worker_link.node.get_logger().warning,
                                 (DriverRefused, ServiceError))
        # lane None: the worker's first lane (E = 1: the worker itself)
        self.lane = worker_link.worker_id * endpoints.envs_per_worker if lane is None else lane
        self.prefix = endpoints.driver(self.lane)
        self.driver = DriverClient(worker_link, self.prefix, endpoints.driver_timeouts)
        self.batch, self.env_index = None, self.lane % endpoints.envs_per_worker
        if self.lane in endpoints.step_batch_lanes:
            self.batch = worker_link.stepper(endpoints.batch_node(endpoints.worker_of(self.lane)))

    def _idle(self, what: str) -> None:
        if self.batch is not None and self.batch.busy(self.env_index):
            raise RuntimeError(f'{self.prefix}: {what} while its batched step is in flight (step_wait first)')

    @staticmethod
    def _image(observation):
        from trl_common.ros.convert import image_from_msg
        return image_from_msg(observation.image)

    def reset_to(self, start) -> np.ndarray:
        """`start`: None (task start), a trl_msgs/TaskState from the curriculum, or a trl_common TaskState (a
        demonstration's, trl_learning.demonstrations). A reset / set_state the driver
        does not answer (after the link's retries, within the service's deadline) is made again as a new call, up
        to Endpoints.driver_failures calls in all; then it is raised, naming the driver (it is taken for down). A
        refusal (DriverRefused) is raised at once: the same state would be refused again."""
        self._idle('reset_to')
        if isinstance(start, TaskState):
            from trl_common.ros.convert import state_to_msg
            start = state_to_msg(start)
        limit = self.link.endpoints.driver_failures
        for call in range(1, limit + 1):
            try:
                response = self.driver.reset() if start is None else self.driver.set_state(start)
                break
            except ServiceError as exc:
                if call == limit:
                    raise ServiceError(f'{exc} ({limit} failed calls in a row)') from exc
                self.link.node.get_logger().warning(f'{exc}: calling it again ({call} of {limit} failed calls in a '
                                                    f'row before the run stops)')
        observation = self._image(response.observation)
        self.faults.seen(observation)
        return observation

    def progress(self) -> Optional[float]:
        """How far through the task the driver's state is, in [0, 1], as Endpoints.progress says to measure it;
        None when it says nothing. One get_state; ValueError naming the extra when the driver's states lack it."""
        from trl_learning.task_start_eval import progress_fraction
        if not self.link.endpoints.progress:
            return None
        return progress_fraction(self.driver.get_state().state, self.link.endpoints.progress, self.prefix)

    def _as_step(self, r) -> Step:
        terms = dict(zip(r.reward.names, r.reward.values)) or {'task': r.reward.total}
        return Step(self._image(r.observation), terms, bool(r.terminated), bool(r.truncated))

    def step(self, action: int) -> Step:
        self._idle('step')
        return self._survive(lambda: self._as_step(self.driver.step(action)))

    def _survive(self, take) -> Step:
        """A step the driver refused or did not answer (after the link's retries, within timeout_s): the core
        policy of trl_learning.driver_faults, shared with the embedded engine."""
        return self.faults.take(take)

    def step_async(self, action: int) -> None:
        """Send the step (a batched lane: record it for its node's next StepBatch); `step_wait` takes its answer
        (other lanes' steps are sent in between)."""
        if self.batch is not None:
            self.batch.put(self.env_index, action)
        else:
            self.driver.step_async(action)

    def step_wait(self) -> Step:
        """The answer to step_async: DriverRefused or ServiceError naming this driver's step service (a batched
        lane: its node's step_batch service; the first lane to wait sends the batch)."""
        if self.batch is not None:
            return self._survive(lambda: self._as_step(self.batch.take(self.env_index)))
        return self._survive(lambda: self._as_step(self.driver.step_wait()))


@dataclasses.dataclass
class SimEnvFactory:
    """env_factory of A3C.train: lane `lane`'s SimServiceEnv, on the process's link (of worker lane // E)."""

    endpoints: Endpoints

    def __call__(self, lane: int) -> SimServiceEnv:
        return SimServiceEnv(link(self.endpoints.worker_of(lane), self.endpoints), lane)


def check_drivers(worker_link: ServiceLink, endpoints: Endpoints, workers: int,
                  services=('reset', 'set_state', 'step')) -> None:
    """Before training: every lane's driver serves `services` (all waited for at once, up to the link's
    timeout_s). A driver missing while another lane of its worker has one (a sim_node started with fewer
    environments than a3c.envs_per_worker) is a ValueError naming the parameter and the service (the node exits
    2); a worker none of whose drivers is up is a ServiceError naming the service, as for any peer not there.
    Returns the lanes that step through their sim node's ~/step_batch (`Endpoints.step_batch_lanes`, see
    `batch_lanes`)."""
    from trl_msgs.srv import Reset, SetState, Step
    types = {'reset': Reset, 'set_state': SetState, 'step': Step}
    e = endpoints.envs_per_worker
    wanted = {}
    for lane in range(workers * e):
        for name in services:
            service = f'{endpoints.driver(lane)}/{name}'
            wanted[lane, service] = worker_link.client(types[name], service)
    deadline = time.monotonic() + worker_link.timeout_s
    while True:
        missing = [key for key, client in wanted.items() if not client.service_is_ready()]
        if not missing or time.monotonic() > deadline:
            break
        worker_link.executor.spin_once(timeout_sec=0.05)
    if not missing:
        return batch_lanes(worker_link, endpoints, workers)
    lane, name = missing[0]
    w = endpoints.worker_of(lane)
    found = sorted({ln for ln, _ in set(wanted) - set(missing) if endpoints.worker_of(ln) == w})
    if not found:
        raise ServiceError(f'{name}: no such service after {worker_link.timeout_s} s (is the node up?)')
    raise ValueError(f'parameter a3c.envs_per_worker = {e}: lane {lane - w * e} of worker {w} has no driver (no '
                     f'service {name} after {worker_link.timeout_s} s; lane {found[0] - w * e} has '
                     f'{endpoints.driver(found[0])}): start its sim_node with -p envs:={e} or more, or point '
                     f'sim_node_format = {endpoints.sim_node_format!r} at a driver per lane')


def batch_lanes(worker_link: ServiceLink, endpoints: Endpoints, workers: int, grace_s: float = 2.0) -> tuple:
    """The lanes that can step through their worker's sim node's ~/step_batch: in the default mapping with E > 1
    (`Endpoints.batch_node`), where the node serves it (looked for up to `grace_s` after its lanes' services were
    found), environments k below the count the node reports to an empty StepBatch (the probe steps nothing).
    Any other lane (a robot driver, a format with {env} or {lane}, a node without the service, a lane served by
    another driver) steps its own ~/step."""
    from trl_msgs.srv import StepBatch
    e = endpoints.envs_per_worker
    nodes = {w: endpoints.batch_node(w) for w in range(workers)}
    clients = {w: worker_link.client(StepBatch, f'{node}/step_batch') for w, node in nodes.items() if node}
    deadline = time.monotonic() + min(grace_s, worker_link.timeout_s)
    while clients and not all(c.service_is_ready() for c in clients.values()) and time.monotonic() < deadline:
        worker_link.executor.spin_once(timeout_sec=0.05)
    lanes = []
    for w, client in clients.items():
        if client.service_is_ready():
            probe = worker_link.call(StepBatch, f'{nodes[w]}/step_batch', StepBatch.Request())
            if probe.success:
                lanes += [w * e + k for k in range(min(e, int(probe.environments)))]
    return tuple(lanes)


@dataclasses.dataclass
class CurriculumStartSource:
    """Start tickets from the curriculum node (SampleStart); the task start when there is no curriculum."""

    endpoints: Endpoints

    def sample(self, rng) -> StartTicket:
        if not self.endpoints.curriculum:
            return TASK_START
        from trl_msgs.srv import SampleStart
        worker_link = link()
        request = SampleStart.Request(worker_id=str(worker_link.worker_id))
        while True:  # no start yet (before phase 1) or the curriculum failed: wait, keep asking
            r = worker_link.call(SampleStart, f'{self.endpoints.curriculum}/sample_start', request)
            if r.success:
                return StartTicket(int(r.start_id), r.state, int(r.phase_index), int(r.max_steps),
                                   learning_of(r.learning))
            time.sleep(self.endpoints.sample_retry_s)


def learning_of(code: int) -> str:
    """SampleStart's `learning` (its LEARN_* constants) as a start_tickets.LEARNINGS name; ValueError when unknown
    (a curriculum of another version), rather than learning from the episode what it should not."""
    if not 0 <= code < len(LEARNINGS):
        raise ValueError(f'SampleStart: learning = {code}, not one of LEARN_* 0..{len(LEARNINGS) - 1}')
    return LEARNINGS[code]


class ServiceHints:
    """hint_fn for trl_learning.hybrid_reward: one EvaluateTendency call for a whole rollout (hint_source
    'evaluate')."""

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


_TOPIC_HINTS: Dict[str, 'TopicHints'] = {}  # this process's, by topic: one subscription for all its lanes


class TopicHints:
    """hint_fn for trl_learning.hybrid_reward (hint_source 'weights', the default): the hints computed in this
    worker from the tendency node's latched ~/weights (trl_learning.tendency_hints.PublishedHints), no call per
    rollout. The first call waits for the first weights (the node publishes them at its start), up to the link's
    timeout_s; later ones take whatever arrived since, while the link's calls spin."""

    def __init__(self, endpoints: Endpoints):
        from trl_learning.tendency_hints import PublishedHints
        self.topic, self.timeout_s = f'{endpoints.tendency}/weights', endpoints.timeout_s
        self.published, self.subscription = PublishedHints(), None
        self.heard = False

    @classmethod
    def of(cls, endpoints: Endpoints) -> 'TopicHints':
        topic = f'{endpoints.tendency}/weights'
        if topic not in _TOPIC_HINTS:
            _TOPIC_HINTS[topic] = cls(endpoints)
        return _TOPIC_HINTS[topic]

    def _on_weights(self, msg) -> None:
        self.published.offer(msg.model)
        self.heard = True

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        worker_link = link()
        if self.subscription is None:
            from trl_msgs.msg import TendencyWeights
            from trl_common.ros.node_runtime import latched_qos
            self.subscription = worker_link.node.create_subscription(TendencyWeights, self.topic, self._on_weights,
                                                                     latched_qos())
            deadline = time.monotonic() + self.timeout_s
            while not self.heard and time.monotonic() < deadline:
                worker_link.executor.spin_once(timeout_sec=0.05)
            if not self.heard:
                raise ServiceError(f'{self.topic}: no tendency weights after {self.timeout_s} s (is the tendency '
                                   f'node up?)')
        worker_link.executor.spin_once(timeout_sec=0.0)
        refused = self.published.refused
        hints = self.published(observations)
        if self.published.refused != refused:  # a payload that is not one: the weights in use stay
            worker_link.node.get_logger().warning(f'{self.topic}: weights refused, the earlier ones kept: '
                                                  f'{self.published.last_refusal}')
        return hints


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
        hints = None
        if self.trl_config.uses_tendency:
            hints = (TopicHints.of(self.endpoints) if self.endpoints.hint_source == 'weights'
                     else ServiceHints(self.endpoints, self.encoding))
        return HybridReward(self.trl_config, self.max_episode_steps, hints, self.observation_encoding)


class OutcomeSink(EpisodeSink):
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
        worker_link, phase = link(), outcome.phase_index  # the ticket's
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

    def __call__(self, worker_id: int) -> OutcomeSink:
        return OutcomeSink(self.endpoints, self.encoding)


def worker_parts(endpoints: Endpoints, trl_config, max_episode_steps: int, wire_encoding: str,
                 observation_encoding: str) -> dict:
    """What A3C.train takes to run its workers through the node suite (keyword arguments): each lane's driver,
    its hybrid reward with hints from the tendency node, start states from the curriculum, the episode hook.
    `wire_encoding`: the encoding of the images the learner's nodes send one another (hints, labelled
    episodes): the drivers' images as image_from_msg converted them (TaskSpec.learner_image: rgb8, mono8 or
    32FC1); `observation_encoding`: what the network and kernel see."""
    return dict(env_factory=SimEnvFactory(endpoints),
                shaper_factory=ShaperFactory(endpoints, trl_config, max_episode_steps, wire_encoding,
                                             observation_encoding),
                start_source=CurriculumStartSource(endpoints), hook_factory=HookFactory(endpoints, wire_encoding))
