"""curriculum_node: the reverse curriculum of Tendency RL (paper Alg. 1-3) over ROS 2.

    ros2 run trl_learning curriculum_node --ros-args --params-file config/maze7.yaml -p goal_file:=goal.yaml

Services (bad input: success = false and a message; nothing is counted or changed then):
  ~/sample_start    trl_msgs/srv/SampleStart     the next start state for a policy worker
  ~/report_outcome  trl_msgs/srv/ReportOutcome   how the episode from that start ended
  ~/set_keyframes   trl_msgs/srv/SetKeyframes    replace the keyframes (Alg. 3; empty = off), used from the
                                                 next phase on
Topic: ~/phase_status (trl_msgs/PhaseStatus), transient local: a late subscriber gets the latest status.
Calls: the random walks go through its own driver's ~/reset, ~/set_state, ~/step, ~/get_state (parameter
`driver`), the calls a robot driver offers; after each phase, the tendency node's ~/train (variant trl).
Files in run_dir: curriculum.json (resume point after every phase, atomic: a restarted node continues there),
phases.csv (one row per phase), phase_states.csv (the start states of every phase, for the phase scatter),
status.json (the latest status).
The loop (trl_learning.trl_loop) runs in a thread of its own; the service handlers only translate messages to
trl_learning.curriculum_service.
"""
import csv
import dataclasses
import json
import pathlib
import sys
import threading
import time
from typing import List

from trl_learning.checkpoint import atomic_json_save
from trl_learning.curriculum_service import CurriculumClosed, CurriculumService
from trl_learning.driver_env import DriverCurriculumEnv
from trl_learning.ros.state_driver import RosStateDriver
from trl_learning.ros.workers import Endpoints, WorkerLink
from trl_learning.trl_config import TRLConfig
from trl_learning.trl_loop import ResumePoint, run_curriculum
from trl_common.ros.node_runtime import declare_config, guarded, refuse_unknown_parameters, run_node
from trl_common.reply_cache import ReplyCache
from trl_common.ros.task_spec import receive_task_spec
from trl_common.state_files import entry_from_state, load_states, state_from_entry

RESUME_FORMAT = 'trl-curriculum-resume/1'
# TRLConfig fields the curriculum does not use, and the node that does
REWARD_PARAMETERS = {'tendency_scale': 'policy_node', 'revisit_threshold': 'policy_node',
                     'revisit_window_fraction': 'policy_node', 'hint_mapping': 'tendency_node'}


@dataclasses.dataclass
class CurriculumNodeConfig:
    driver: str = '/trl/curriculum/sim_node'
    """Service prefix of the driver the curriculum walks on (its own sim node, or a robot driver)."""
    tendency: str = '/trl/tendency_node'
    """Service prefix of the tendency node, trained after every phase (variant trl)."""
    num_actions: int = 0
    """Size of the driver's discrete action set (random walks draw from it); 0: the driver's task_spec's (set,
    it must agree with it)."""
    goal_file: str = ''
    """YAML (trl_common.state_files) whose first entry is the goal state s^g (paper Assumption 2). Required."""
    keyframes_file: str = ''
    """YAML (trl_common.state_files) of key states (Alg. 3); empty: none until ~/set_keyframes."""
    episode_counters: List[str] = dataclasses.field(default_factory=lambda: ['steps'])
    """Task extras that count time in an episode: zeroed in every start state, ignored by the kernel."""
    task_start_samples: int = 1
    """Resets sampled as P_task (more for tasks with random starts)."""
    nearby_steps: int = 2
    """Random-walk length of SampleNearby (Alg. 1, 3)."""
    phase_episode_budget: int = 5000
    """A phase that is not mastered after this many counted episodes ends unmastered (N_i = the budget)."""
    final_window: int = 20
    """After P_i met P_task: train from the task start until the last final_window episodes succeed >=
    mastery_threshold; then the state is 'done'."""
    service_timeout_s: float = 30.0
    """A driver call without an answer to any attempt after this long fails the curriculum, naming it. The
    tendency update is an action with no fixed deadline: it is waited for while the tendency node is up."""
    service_retry_s: float = 1.0
    """A call whose reply has not come after this long is sent again with the same request_id; each further
    wait doubles, up to service_timeout_s in all."""
    max_keyframes: int = 64
    """Most keyframes ~/set_keyframes accepts (each is tried on the driver before it is accepted)."""
    run_dir: str = ''
    """Folder of curriculum.json, phases.csv, phase_states.csv, status.json; empty: nothing is saved."""

    def validate(self) -> 'CurriculumNodeConfig':
        if not self.goal_file:
            raise ValueError('parameter goal_file: required (a YAML file whose first entry is the goal state)')
        if self.num_actions < 0:
            raise ValueError(f"parameter num_actions = {self.num_actions}: must be >= 1 (or 0: the driver's "
                             f"task_spec's)")
        for name in ('task_start_samples', 'nearby_steps', 'phase_episode_budget', 'final_window'):
            if getattr(self, name) < 1:
                raise ValueError(f'parameter {name} = {getattr(self, name)}: must be >= 1')
        if not 0 < self.service_retry_s <= self.service_timeout_s:
            raise ValueError(f'parameters service_retry_s = {self.service_retry_s} and service_timeout_s = '
                             f'{self.service_timeout_s}: need 0 < service_retry_s <= service_timeout_s')
        if self.max_keyframes < 0:
            raise ValueError(f'parameter max_keyframes = {self.max_keyframes}: must be >= 0')
        for name in ('goal_file', 'keyframes_file'):
            path = getattr(self, name)
            if path and not pathlib.Path(path).is_file():
                raise ValueError(f'parameter {name} = {path!r}: no such file')
        return self


def progress_towards_start(env, states) -> float:
    """1 - (distance from P_i's closest state to the task start) / (distance from the goal to it), in state-vector
    space, clipped to [0, 1]: a rough gauge for the launcher's ETA (the curriculum cannot know how many phases
    are left), not part of the algorithm."""
    import numpy as np
    starts = np.stack([env.state_vector(s) for s in env.task_start_states()])
    def closest(vectors):
        return float(min(np.linalg.norm(starts - v, axis=1).min() for v in vectors))
    full = closest([env.state_vector(env.goal_state())])
    if full <= 0:
        return 1.0
    return float(np.clip(1.0 - closest([env.state_vector(s) for s in states]) / full, 0.0, 1.0))


class RemoteTendency:
    """The loop's classifier is the tendency node: the workers submit episodes, the loop asks for the update
    (the TrainTendency action, waited for while the tendency node is up: an update may take minutes)."""
    held_observations = 0

    def __init__(self, link: WorkerLink, prefix: str, service: CurriculumService, logger):
        from trl_msgs.action import TrainTendency
        self.link, self.name, self.action = link, f'{prefix}/train', TrainTendency
        self.service, self.log = service, logger

    def add_episode(self, observations, success):  # never called: PhaseTraining.episodes is empty here
        raise RuntimeError('curriculum_node: episodes go to the tendency node directly')

    def hints(self, observations):
        raise RuntimeError('curriculum_node: hints are fetched by the policy workers')

    def update(self):
        phase = self.service.status().phase_index
        started = time.monotonic()

        def feedback(msg):
            f = msg.feedback
            if f.epoch == f.epochs or f.epoch % 5 == 0:
                self.log.info(f'tendency update of phase {phase}: epoch {f.epoch}/{f.epochs}, loss {f.loss:.3f}')

        r = self.link.run_action(self.action, self.name, self.action.Goal(phase_index=phase), feedback,
                                 should_stop=lambda: self.service.closed)
        if r.success:
            self.log.info(f'tendency trained on phase {phase}: {r.samples} of {r.held} observations, loss '
                          f'{r.loss:.3f}, accuracy {r.accuracy:.2f}, {time.monotonic() - started:.1f} s')
        else:
            self.log.warning(f'tendency update of phase {phase} refused: {r.message}')


class CurriculumNode:
    def __init__(self):
        import rclpy
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from trl_msgs.msg import PhaseStatus
        from trl_msgs.srv import ReportOutcome, SampleStart, SetKeyframes
        self.node = self.ros_node = node = rclpy.create_node('curriculum_node')
        self.config = declare_config(node, CurriculumNodeConfig).validate()
        try:
            # the reward constants are the policy node's (and hint_mapping the tendency node's): not declared
            # here, so that setting them on the curriculum is refused rather than silently ignored
            self.trl = declare_config(node, TRLConfig, skip=REWARD_PARAMETERS).validate()
        except ValueError as exc:
            raise ValueError(str(exc).replace('TRLConfig.', 'parameter ')) from exc
        refuse_unknown_parameters(node, {name: f'set it on the {owner}' for name, owner in REWARD_PARAMETERS.items()})
        self.run_dir = pathlib.Path(self.config.run_dir) if self.config.run_dir else None
        self.resume = self._read_resume()  # a corrupt resume file is refused now, naming it
        qos = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                         reliability=ReliabilityPolicy.RELIABLE)
        self.PhaseStatus = PhaseStatus
        self.status_pub = node.create_publisher(PhaseStatus, '~/phase_status', qos)
        self._status_lock = threading.Lock()
        self._last_file_write = 0.0
        self._last_state = None
        self._progress = 0.0  # how far the phases have come from the goal towards the task start, 0..1
        self.service = CurriculumService(self.trl.mastery_threshold, self.config.phase_episode_budget,
                                         self.config.final_window, on_change=self._publish)
        self.template = None            # the driver's reset state: what a keyframe must look like
        self._new_keyframes = None      # set by ~/set_keyframes, taken by the loop before its next phase
        self._keyframe_lock = threading.Lock()
        self.driver = None              # the loop's RosStateDriver, once the driver answered
        self._keyframe_link = None
        log = node.get_logger()
        node.create_service(SampleStart, '~/sample_start', guarded(log, self._sample))
        # a retried report (its reply was lost) gets the first answer, not a "reported already" refusal
        node.create_service(ReportOutcome, '~/report_outcome', guarded(log, self._report, ReplyCache()))
        node.create_service(SetKeyframes, '~/set_keyframes', guarded(log, self._set_keyframes))
        self._publish(self.service.status())
        link = self._check_link()
        try:  # the driver's task: a node that cannot serve it refuses to start, naming the field
            topic = f'{self.config.driver.rstrip("/")}/task_spec'
            spec = receive_task_spec(link.node, link.executor, topic, self.config.service_timeout_s)
            self.config.num_actions = spec.served({'num_actions': self.config.num_actions}, topic)['num_actions']
        except BaseException:
            link.close()
            raise
        self.thread = threading.Thread(target=self._loop, name='trl_loop', daemon=True)
        self.thread.start()

    # ------------------------------------------------------------------ services
    def _sample(self, request, response):
        from trl_common.ros.convert import state_to_msg
        ticket = self.service.sample(request.worker_id)
        response.start_id, response.phase_index = ticket.start_id, ticket.phase_index
        response.state = state_to_msg(ticket.state)
        response.success = True
        return response

    def _report(self, request, response):
        refused = self.service.status().refused_outcomes
        try:
            response.phase_advanced = self.service.report(int(request.start_id), int(request.phase_index),
                                                          bool(request.success), int(request.steps))
        except ValueError:
            if self.service.status().refused_outcomes != refused:
                self._publish(self.service.status())  # the status counts refused reports as they come
            raise
        response.success = True
        return response

    def _set_keyframes(self, request, response):
        from trl_common.ros.convert import state_from_msg
        msg = request.keyframes
        if msg.names and len(msg.names) != len(msg.keyframes):
            raise ValueError(f'{len(msg.names)} names for {len(msg.keyframes)} keyframes')
        if len(msg.keyframes) > self.config.max_keyframes:
            raise ValueError(f'{len(msg.keyframes)} keyframes: at most {self.config.max_keyframes} '
                             f'(parameter max_keyframes)')
        if self.template is None or self.driver is None:
            raise ValueError('the driver has not answered yet; try again when phase 1 has started')
        states = []
        for i, key in enumerate(msg.keyframes):
            state = state_from_msg(key)
            try:
                state.check_shape()
            except ValueError as exc:
                raise ValueError(f'keyframe {i}: {exc}') from exc
            for what, mine, theirs in (('joints', state.joint_names, self.template.joint_names),
                                       ('objects', state.object_names, self.template.object_names),
                                       ('extras', state.extra_names, self.template.extra_names)):
                if list(mine) != list(theirs):
                    raise ValueError(f'keyframe {i}: {what} {list(mine)}, the driver\'s states have {list(theirs)}')
            states.append(self.env.fresh(state))
        self.driver.try_states(states, self._check_link())  # refused now, naming the keyframe, not mid-run
        with self._keyframe_lock:
            self._new_keyframes = states
        response.success = True
        response.message = f'{len(states)} keyframes, used from the next phase on' if states else 'keyframes off'
        return response

    def _check_link(self) -> WorkerLink:
        """The service thread's own link to the driver (a WorkerLink belongs to one thread). Made, with its two
        clients, when the node starts: discovery then happens before the first ~/set_keyframes, not inside it
        (it took ~2 s, and the single-threaded node answers no worker meanwhile)."""
        if self._keyframe_link is None:
            from trl_msgs.srv import GetState, SetState
            self._keyframe_link = WorkerLink(0, Endpoints(timeout_s=self.config.service_timeout_s,
                                                          retry_after_s=self.config.service_retry_s),
                                             node_name='curriculum_keyframe_check')
            driver = self.config.driver.rstrip('/')
            self._keyframe_link.client(SetState, f'{driver}/set_state')
            self._keyframe_link.client(GetState, f'{driver}/get_state')
        return self._keyframe_link

    def _take_keyframes(self):
        with self._keyframe_lock:
            new, self._new_keyframes = self._new_keyframes, None
        return new

    # ------------------------------------------------------------------ status and files
    def _publish(self, status) -> None:
        msg = self.PhaseStatus(phase_index=status.phase_index, k=status.k, step_size=status.step_size,
                               iterations=status.iterations, success_rate=status.success_rate,
                               keyframe_jumps=status.keyframe_jumps, keyframes_left=status.keyframes_left,
                               refused_outcomes=status.refused_outcomes, state=status.state,
                               message=status.message)
        msg.header.stamp = self.node.get_clock().now().to_msg()
        with self._status_lock:
            self.status_pub.publish(msg)
            now = time.monotonic()
            changed = (status.state, status.phase_index) != self._last_state
            if self.run_dir is not None and (changed or now - self._last_file_write > 1.0):
                self._last_file_write, self._last_state = now, (status.state, status.phase_index)
                atomic_json_save(dict(dataclasses.asdict(status), wall_time=time.time(), progress=self._progress),
                                 self.run_dir / 'status.json')

    def _append_csv(self, name: str, header: List[str], rows) -> None:
        if self.run_dir is None:
            return
        path = self.run_dir / name
        new = not path.exists()
        with open(path, 'a', newline='') as f:
            writer = csv.writer(f)
            if new:
                writer.writerow(header)
            writer.writerows(rows)

    def _on_phase_start(self, start) -> None:
        self._progress = progress_towards_start(self.env, start.states)
        self.service.announce(start.step_size, start.keyframe_jumps, start.keyframes_left)
        names = self.env.vector_names(start.states[0])
        self._append_csv('phase_states.csv', ['phase_index', 'source', 'slot'] + names,
                         [[start.index, start.source, i] + [f'{v:.6g}' for v in self.env.state_vector(s)]
                          for i, s in enumerate(start.states)])

    def _on_phase(self, record) -> None:
        ext = record.extension
        self._append_csv('phases.csv', ['wall_time', 'phase_index', 'source', 'size', 'step_size', 'iterations',
                                        'mastered', 'extension_status', 'candidates', 'too_hard', 'too_easy'],
                         [[f'{time.time():.3f}', record.index, record.source, record.size, record.step_size,
                           record.iterations, int(record.mastered), ext.status if ext else '',
                           ext.candidates if ext else 0, ext.too_hard if ext else 0, ext.too_easy if ext else 0]])
        self.node.get_logger().info(f'phase {record.index} ({record.source}, x = {record.step_size}) trained in '
                                    f'{record.iterations} episodes, mastered: {record.mastered}')

    def _save_resume(self, point: ResumePoint, status: str = 'training') -> None:
        if self.run_dir is None:
            return
        atomic_json_save({'format': RESUME_FORMAT, 'status': status, 'phases_done': point.phases_done,
                          'current': [entry_from_state(str(i), s) for i, s in enumerate(point.current)],
                          'n_i': point.n_i, 'earlier_n': point.earlier_n, 'keyframes_used': point.keyframes_used,
                          'failures': point.failures}, self.run_dir / 'curriculum.json')

    def _read_resume(self):
        if self.run_dir is None or not (self.run_dir / 'curriculum.json').exists():
            return None
        path = self.run_dir / 'curriculum.json'
        try:
            data = json.loads(path.read_text())
            if data.get('format') != RESUME_FORMAT:
                raise ValueError(f'not a {RESUME_FORMAT} file')
            _ = (int(data['phases_done']), list(data['current']), float(data['n_i']), list(data['earlier_n']),
                 list(data['keyframes_used']), str(data['status']))
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ValueError(f'{path}: cannot resume from it: {exc}') from exc
        return data

    # ------------------------------------------------------------------ the loop thread
    def _loop(self) -> None:
        log = self.node.get_logger()
        cfg = self.config
        link = None
        try:
            link = WorkerLink(0, Endpoints(timeout_s=cfg.service_timeout_s,
                                                retry_after_s=cfg.service_retry_s), node_name='curriculum_loop')
            driver = RosStateDriver(link, cfg.driver, cfg.num_actions)
            self.template = driver.reset()
            [(_, goal)] = load_states(cfg.goal_file, self.template, 'goal')[:1]
            self.env = DriverCurriculumEnv(driver, goal, cfg.episode_counters, cfg.task_start_samples,
                                           cfg.nearby_steps)
            self.driver = driver  # ~/set_keyframes may check keyframes on it from now on
            keyframes = None
            if cfg.keyframes_file:
                keyframes = [self.env.fresh(s) for _, s in load_states(cfg.keyframes_file, self.template,
                                                                         'keyframe')]
            tendency = RemoteTendency(link, cfg.tendency, self.service, log) if self.trl.uses_tendency else None
            resume = None
            if self.resume is not None:
                data = self.resume
                resume = ResumePoint(int(data['phases_done']),
                                     [self.env.fresh(state_from_entry(e, self.template, 'curriculum.json'))
                                      for e in data['current']],
                                     float(data['n_i']), [float(v) for v in data['earlier_n']],
                                     [int(v) for v in data['keyframes_used']], int(data.get('failures', 0)))
                self.service.resume_at(resume.phases_done)
                log.info(f'resuming after phase {resume.phases_done} ({data["status"]})')
            if self.resume is not None and self.resume['status'] == 'done':
                message = f'resumed a finished curriculum (phase {resume.phases_done})'
            else:
                result = run_curriculum(self.env, self.service, self.trl, tendency=tendency, keyframes=keyframes,
                                        on_phase=self._on_phase, on_phase_start=self._on_phase_start,
                                        on_checkpoint=self._save_resume, resume=resume,
                                        keyframe_updates=self._take_keyframes)
                if result.status != 'done':
                    self.service.finish('failed', result.message)
                    log.error(f'curriculum failed: {result.message}')
                    return
                message = result.message
                self._save_resume(ResumePoint(len(result.phases) + (resume.phases_done if resume else 0),
                                              result.final_phase, 0.0, [], []), status='done')
            log.info(f'{message}; training from the task start until {self.trl.mastery_threshold:.0%} of '
                     f'{cfg.final_window} episodes succeed')
            self.service.train_final(self.env.task_start_states())
            self.service.finish('done', f'{message}; the task start is mastered', self.env.task_start_states())
            log.info('curriculum done')
        except CurriculumClosed:
            pass
        except Exception as exc:  # a refused goal, a dead driver: the status says why, the node stays up
            message = f'{type(exc).__name__}: {exc}'
            log.error(f'curriculum failed: {message}')
            self.service.finish('failed', message)
        finally:
            if link is not None:
                link.close()

    def close(self) -> None:
        self.service.close()
        self.thread.join(timeout=2)  # a loop stuck in a driver call is a daemon: it must not hold the exit
        if self._keyframe_link is not None:
            self._keyframe_link.close()


def main(args=None):
    usage = ('usage: curriculum_node --ros-args -p goal_file:=GOAL.yaml [--params-file FILE -p run_dir:=DIR ...]\n'
             + __doc__.split('\n\n')[1])
    return run_node('curriculum_node', CurriculumNode, usage, args, on_close=lambda c: c.close())


if __name__ == '__main__':
    sys.exit(main())
