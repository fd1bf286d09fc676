"""tendency_node: serves tendency hints and trains the tendency classifier (paper Sec. 4.1) over ROS 2.

    ros2 run trl_learning tendency_node --ros-args -p run_dir:=runs/maze40
    ros2 run trl_learning tendency_node --ros-args -p task_spec:="" -p obs_shape:="[9, 9]" -p encoding:=mono8

The observations' shape and encodings come from the driver's latched ~/task_spec (parameter task_spec; those
set here must agree with it, or the node refuses to start naming the field); with task_spec empty the node runs
standalone and they are set here.

Services and action (bad input gets success = false and a message; nothing is stored or changed then):
  ~/evaluate  trl_msgs/srv/EvaluateTendency     a batch of observations -> P(success) and hints (one call a
                                                rollout); served beside training, from the previous weights
                                                until an update is in
  ~/submit    trl_msgs/srv/SubmitEpisodes       labelled episodes of the curriculum's phase, held (a uniform
                                                sample of at most max_train_observations) until ~/train
  ~/train     trl_msgs/action/TrainTendency     (action) update from the previous weights on the held data,
                                                then drop it, then save the model (atomically) to
                                                <run_dir>/tendency.pt; feedback after every epoch; cancelable
Phases (trl_learning.tendency_phases): the node follows <curriculum>/phase_status and takes episodes and
updates of the curriculum's phase only; stale, unknown and far-future phases are refused. A goal for a phase
trained already returns that update's result again (a retried goal trains once). tendency.pt also keeps the
weights from before the last update: when a resumed curriculum redoes a phase the model was already updated on
(a kill between the two saves), the node rolls back to them, so the files of a run always agree.
Topic: ~/weights (trl_msgs/TendencyWeights, transient local): the classifier's weights at start (a loaded
model), after every update and after a rollback; the policy workers hint from them (trl_learning.tendency_hints),
~/evaluate stays for other clients.
Executor: multi-threaded; hints, submissions and training run in callback groups of their own.
At start the model is loaded from <run_dir>/tendency.pt when there is one. The node only translates messages;
the classifier is trl_learning.tendency.TendencyClassifier.
"""
import pathlib
import sys

import numpy as np
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.node import Node
from trl_msgs.action import TrainTendency
from trl_msgs.msg import PhaseStatus, TendencyWeights
from trl_msgs.srv import EvaluateTendency, SubmitEpisodes

from trl_learning.tendency import TendencyClassifier
from trl_learning.tendency_config import TendencyNodeConfig
from trl_learning.tendency_hints import weights_payload
from trl_learning.tendency_inputs import ClassifierInputs
from trl_learning.tendency_service import TendencyService
from trl_common.ros.node_runtime import clip, declare_config, guarded, latched_qos, run_node
from trl_common.reply_cache import ReplyCache
from trl_common.ros.convert import image_from_msg
from trl_common.ros.task_spec import receive_task_spec_on


class TendencyNode(Node):
    def __init__(self):
        super().__init__('tendency_node')
        self.config = cfg = declare_config(self, TendencyNodeConfig).validate()  # read-only, described
        if cfg.task_spec:
            cfg.serve(receive_task_spec_on(self, cfg.task_spec, cfg.task_spec_timeout_s), cfg.task_spec)
        self.inputs = ClassifierInputs(cfg.obs_shape, cfg.received_encoding, cfg.observation_encoding,
                                       cfg.max_request_observations)
        self.net_shape = self.inputs.net_shape
        self.classifier = TendencyClassifier(self.net_shape, cfg.hint_mapping, cfg.learning_rate, cfg.epochs,
                                             seed=cfg.seed, max_observations=cfg.max_train_observations)
        model_path = pathlib.Path(cfg.run_dir) / 'tendency.pt' if cfg.run_dir else None
        self.core = TendencyService(self.classifier, cfg.hint_mapping, model_path, bool(cfg.curriculum),
                                    self.get_logger())
        # the weights for the policy workers' own hints (trl_learning.tendency_hints), latched
        self.weights_pub = self.create_publisher(TendencyWeights, '~/weights', latched_qos())
        self.core.on_weights = self._publish_weights
        self.core.load()
        self._publish_weights()  # untrained too: a worker's first hint waits for the first weights
        hints, data = MutuallyExclusiveCallbackGroup(), MutuallyExclusiveCallbackGroup()
        log = self.get_logger()
        self.create_service(EvaluateTendency, '~/evaluate', guarded(log, self._evaluate), callback_group=hints)
        self.create_service(SubmitEpisodes, '~/submit', guarded(log, self._submit, ReplyCache()),
                            callback_group=data)
        # reentrant: cancel and result requests are served while a goal trains
        self.action = ActionServer(self, TrainTendency, '~/train', self._train,
                                   goal_callback=lambda _: GoalResponse.ACCEPT,
                                   cancel_callback=lambda _: CancelResponse.ACCEPT,
                                   callback_group=ReentrantCallbackGroup())
        if cfg.curriculum:
            self.create_subscription(PhaseStatus, f'{cfg.curriculum.rstrip("/")}/phase_status', self._on_status,
                                     latched_qos(), callback_group=data)

    def _publish_weights(self) -> None:
        """~/weights after every change of the weights (called by the core under its lock)."""
        cfg, c = self.config, self.classifier
        payload = weights_payload(c, cfg.obs_shape, cfg.received_encoding, cfg.observation_encoding,
                                  self.core.gate.trained_phase)
        msg = TendencyWeights(trained_phase=int(self.core.gate.trained_phase), updates=int(c.updates),
                              trained=bool(c.trained), model=payload)
        msg.header.stamp = self.get_clock().now().to_msg()
        self.weights_pub.publish(msg)

    def _batch(self, observations) -> np.ndarray:
        """Observation messages -> one checked array in the classifier's layout."""
        self.inputs.check_count(len(observations))  # before any is decoded
        frames = [(o.image.encoding, lambda o=o: image_from_msg(o.image)) for o in observations]
        return self.classifier.check_batch(self.inputs.batch(frames))

    def _evaluate(self, request, response):
        probs, hints = self.core.hints(self._batch(request.observations))
        response.probabilities = [float(p) for p in probs]
        response.hints = [float(h) for h in hints]
        response.success = True
        return response

    def _submit(self, request, response):
        if not request.episodes:
            raise ValueError('no episodes in the request')
        self.inputs.check_count(sum(len(e.observations) for e in request.episodes))
        phases = {int(e.phase_index) for e in request.episodes}
        if len(phases) != 1:
            raise ValueError(f'episodes of phases {sorted(phases)[:5]} in one request: one phase at a time')
        episodes = [(self._batch(e.observations), bool(e.success)) for e in request.episodes]  # all checked first
        response.stored_observations = self.core.submit(phases.pop(), episodes)
        response.success = True
        return response

    def _on_status(self, msg) -> None:
        self.core.on_status(int(msg.phase_index), msg.state)

    def _train(self, goal_handle):
        feedback = TrainTendency.Feedback()

        def on_epoch(epoch, epochs, loss):
            feedback.epoch, feedback.epochs, feedback.loss = epoch, epochs, float(loss)
            goal_handle.publish_feedback(feedback)
            return not goal_handle.is_cancel_requested

        r = self.core.train(int(goal_handle.request.phase_index), on_epoch)
        {'succeeded': goal_handle.succeed, 'aborted': goal_handle.abort, 'canceled': goal_handle.canceled}[r.outcome]()
        return TrainTendency.Result(success=r.success, message=clip(r.message), loss=float(r.loss),
                                    accuracy=float(r.accuracy), samples=int(r.samples), held=int(r.held))


def main(args=None):
    usage = ('usage: tendency_node [--ros-args -p obs_shape:="[9, 9]" -p encoding:=mono8 -p run_dir:=DIR ...]\n'
             + __doc__.split('\n\n')[1])
    return run_node('tendency_node', TendencyNode, usage, args, threads=4)


if __name__ == '__main__':
    sys.exit(main())
