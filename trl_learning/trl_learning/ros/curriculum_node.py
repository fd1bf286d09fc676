"""curriculum_node: the reverse curriculum of Tendency RL (paper Alg. 1-3) over ROS 2.

    ros2 run trl_learning curriculum_node --ros-args --params-file config/maze7.yaml -p goal_file:=goal.yaml

Services (bad input: success = false and a message; nothing is counted or changed then):
  ~/sample_start    trl_msgs/srv/SampleStart     the next start state for a policy worker
  ~/report_outcome  trl_msgs/srv/ReportOutcome   how the episode from that start ended
  ~/set_keyframes   trl_msgs/srv/SetKeyframes    replace the keyframes (Alg. 3; empty = off) from the next phase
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
from trl_common.ros.node_runtime import declare_checked, guarded, latched_qos, refuse_unknown_parameters, run_node
from trl_common.ros.task_spec import receive_task_spec
from trl_learning.curriculum_config import REWARD_PARAMETERS, CurriculumNodeConfig
from trl_learning.curriculum_files import RunLog, read_resume
from trl_learning.curriculum_run import open_env, run_to_the_end
from trl_learning.curriculum_service import CurriculumService
from trl_learning.keyframe_mailbox import KeyframeMailbox
from trl_learning.ros.remote_tendency import RemoteTendency
from trl_learning.ros.state_driver import RosStateDriver, keyframe_check_link
from trl_learning.ros.workers import Endpoints, WorkerLink
from trl_learning.start_tickets import LEARNINGS
from trl_learning.trl_config import TRLConfig


class CurriculumNode:
    def __init__(self):
        import rclpy
        from trl_msgs.msg import PhaseStatus
        from trl_msgs.srv import ReportOutcome, SampleStart, SetKeyframes
        self.node = self.ros_node = node = rclpy.create_node('curriculum_node')
        self.config = declare_checked(node, CurriculumNodeConfig)
        # the reward constants are the policy node's (and hint_mapping the tendency node's): not declared here,
        # so that setting them on the curriculum is refused rather than silently ignored
        self.trl = declare_checked(node, TRLConfig, skip=REWARD_PARAMETERS)
        refuse_unknown_parameters(node, {name: f'set it on the {owner}' for name, owner in REWARD_PARAMETERS.items()})
        run_dir = pathlib.Path(self.config.run_dir) if self.config.run_dir else None
        self.run_log = RunLog(run_dir)
        # a corrupt resume file is refused now, naming it
        self.resume = read_resume(run_dir / 'curriculum.json') if run_dir is not None else None
        self.PhaseStatus = PhaseStatus
        self.status_pub = node.create_publisher(PhaseStatus, '~/phase_status', latched_qos())
        self._status_lock = threading.Lock()
        self.service = CurriculumService.for_node(self.trl.mastery_threshold, self.config, self._publish)
        self.keyframes = KeyframeMailbox(self.config.max_keyframes)  # ~/set_keyframes -> the loop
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
            served = spec.served({'num_actions': self.config.num_actions,
                                  'episode_counters': self.config.episode_counters}, topic)
            self.config.num_actions = served['num_actions']
            self.config.episode_counters = list(served['episode_counters'])
        except BaseException:
            link.close()
            raise
        self.frame_id = 'world'  # the driver's frame, once its first reset has answered (RosStateDriver.frame_id)
        self.thread = threading.Thread(target=self._loop, name='trl_loop', daemon=True)
        self.thread.start()

    # ------------------------------------------------------------------ services
    def _sample(self, request, response):
        from trl_common.ros.convert import state_to_msg
        ticket = self.service.sample(request.worker_id)
        response.start_id, response.phase_index = ticket.start_id, ticket.phase_index
        response.max_steps = ticket.max_steps
        response.learning = LEARNINGS.index(ticket.learning)
        response.state = state_to_msg(ticket.state, frame_id=self.frame_id)  # the driver's frame
        response.success = True
        return response

    def _report(self, request, response):
        response.phase_advanced = self.service.report(int(request.start_id), int(request.phase_index),
                                                      bool(request.success), int(request.steps))
        response.success = True
        return response

    def _set_keyframes(self, request, response):
        from trl_common.ros.convert import state_from_msg
        msg = request.keyframes
        response.message = self.keyframes.submit([state_from_msg(key) for key in msg.keyframes], msg.names,
                                                 self._check_link())
        response.success = True
        return response

    def _check_link(self):
        if self._keyframe_link is None:
            self._keyframe_link = keyframe_check_link(self.config.driver, self.config.service_timeout_s,
                                                      self.config.service_retry_s)
        return self._keyframe_link

    # ------------------------------------------------------------------ status
    def _publish(self, status) -> None:
        from trl_common.ros.convert import msg_from_fields
        msg = msg_from_fields(self.PhaseStatus, status, self.node.get_clock().now().to_msg())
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
            driver = RosStateDriver(link, cfg.driver, cfg.num_actions, cfg.driver_timeouts(cfg.service_retry_s))
            template, env, keyframes = open_env(driver, cfg)
            self.frame_id = driver.frame_id  # what its reset answered in: the start states handed out carry it
            self.keyframes.open(env, template, driver)  # ~/set_keyframes may check keyframes from now on
            tendency = RemoteTendency(link, cfg.tendency, self.service, log) if self.trl.uses_tendency else None
        except Exception as exc:  # a refused goal, a dead driver: the status says why, the node stays up
            log.error(f'curriculum failed: {type(exc).__name__}: {exc}')
            self.service.finish('failed', f'{type(exc).__name__}: {exc}')
            if link is not None:
                link.close()
            return
        try:
            run_to_the_end(env, self.service, self.trl, self.run_log, log, final_window=cfg.final_window,
                           tendency=tendency, keyframes=keyframes, resume_data=self.resume, template=template,
                           keyframe_updates=self.keyframes.take)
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
