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
import pathlib
import sys
import threading

from trl_common.reply_cache import ReplyCache
from trl_common.ros.node_runtime import declare_config, guarded, refuse_unknown_parameters, run_node
from trl_common.ros.task_spec import receive_task_spec
from trl_common.state_files import load_states
from trl_learning.curriculum_config import REWARD_PARAMETERS, CurriculumNodeConfig
from trl_learning.curriculum_files import RunLog, read_resume
from trl_learning.curriculum_run import run_to_the_end
from trl_learning.curriculum_service import CurriculumService
from trl_learning.driver_env import DriverCurriculumEnv
from trl_learning.ros.remote_tendency import RemoteTendency
from trl_learning.ros.state_driver import RosStateDriver
from trl_learning.ros.workers import Endpoints, WorkerLink
from trl_learning.trl_config import TRLConfig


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
        run_dir = pathlib.Path(self.config.run_dir) if self.config.run_dir else None
        self.run_log = RunLog(run_dir)
        # a corrupt resume file is refused now, naming it
        self.resume = read_resume(run_dir / 'curriculum.json') if run_dir is not None else None
        qos = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                         reliability=ReliabilityPolicy.RELIABLE)
        self.PhaseStatus = PhaseStatus
        self.status_pub = node.create_publisher(PhaseStatus, '~/phase_status', qos)
        self._status_lock = threading.Lock()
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
        states = [self.env.start_like(state_from_msg(key), self.template, f'keyframe {i}')
                  for i, key in enumerate(msg.keyframes)]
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

    # ------------------------------------------------------------------ status
    def _publish(self, status) -> None:
        msg = self.PhaseStatus(phase_index=status.phase_index, k=status.k, step_size=status.step_size,
                               iterations=status.iterations, success_rate=status.success_rate,
                               keyframe_jumps=status.keyframe_jumps, keyframes_left=status.keyframes_left,
                               refused_outcomes=status.refused_outcomes, state=status.state,
                               message=status.message)
        msg.header.stamp = self.node.get_clock().now().to_msg()
        with self._status_lock:
            self.status_pub.publish(msg)
            self.run_log.status(status)

    # ------------------------------------------------------------------ the loop thread
    def _loop(self) -> None:
        """The loop thread: the environment over this node's driver, then curriculum_run.run_to_the_end."""
        cfg, log, link = self.config, self.node.get_logger(), None
        try:
            link = WorkerLink(0, Endpoints(timeout_s=cfg.service_timeout_s, retry_after_s=cfg.service_retry_s),
                              node_name='curriculum_loop')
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
        except Exception as exc:  # a refused goal, a dead driver: the status says why, the node stays up
            log.error(f'curriculum failed: {type(exc).__name__}: {exc}')
            self.service.finish('failed', f'{type(exc).__name__}: {exc}')
            if link is not None:
                link.close()
            return
        try:
            run_to_the_end(self.env, self.service, self.trl, self.run_log, log, final_window=cfg.final_window,
                           tendency=tendency, keyframes=keyframes, resume_data=self.resume, template=self.template,
                           keyframe_updates=self._take_keyframes)
        finally:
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
