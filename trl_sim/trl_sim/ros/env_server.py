"""One environment of sim_node: its four driver services, topics and latched task spec, under a namespace below
the node ('' = the node's own name, the one-environment case). The task logic is trl_sim's pure core; this only
translates messages."""
from builtin_interfaces.msg import Time
from rclpy.node import Node
from rclpy.qos import QoSDurabilityPolicy, QoSProfile, qos_profile_sensor_data
from sensor_msgs.msg import CameraInfo, Image, JointState
from trl_msgs.msg import Action
from trl_msgs.srv import GetState, Reset, SetState, Step

from trl_common.ros import convert as ros_convert
from trl_common.ros.node_runtime import guarded
from trl_common.reply_cache import ReplyCache
from trl_common.ros.task_spec import publish_task_spec


class EnvServer:
    """One environment's services and topics under `ns` below the node ('' : the node's own name).

    `clock`: the node's SimClock (trl_sim.sim_clock) when it owns /clock; `ticks`: this environment's steps
    advance it; `sim_stamps`: stamps are that clock's time (the node runs with use_sim_time), else the node's
    clock. `frames`: publish /tf (and /tf_static once) for this environment's task, if it has frames.
    `image_qos`: 'sensor_data' or 'reliable', offered on image_raw and camera_info."""

    def __init__(self, node: Node, task, ns: str, frame_id: str, free_run: bool, *, clock=None, ticks=False,
                 sim_stamps=False, frames=False, image_qos='sensor_data'):
        self.node, self.task = node, task
        self.camera_info = task.camera_info() if hasattr(task, 'camera_info') else None  # mazes have no camera
        self.frame_id = frame_id or ('camera_optical_frame' if self.camera_info is not None else 'camera')
        self.encoding = task.observation_spec.encoding
        self.has_joints = bool(task.get_state().joint_names)
        self.clock, self.ticks, self.sim_stamps = clock, ticks and clock is not None, sim_stamps and clock is not None
        at = f'~/{ns}/' if ns else '~/'
        images = qos_profile_sensor_data if image_qos == 'sensor_data' else QoSProfile(depth=10)
        self.image_pub = node.create_publisher(Image, at + 'image_raw', images)
        # advertised only where published: a maze has no camera model and no joints
        self.info_pub = (node.create_publisher(CameraInfo, at + 'camera_info', images)
                         if self.camera_info is not None else None)
        # public (the node's namespace), where robot_state_publisher in that namespace listens
        self.joint_pub = (node.create_publisher(JointState, f'{ns}/joint_states' if ns else 'joint_states', 10)
                          if self.has_joints else None)
        self.tf_pub = None
        if frames and hasattr(task, 'frames'):
            from tf2_msgs.msg import TFMessage
            self.TFMessage = TFMessage
            self.tf_pub = node.create_publisher(TFMessage, '/tf', QoSProfile(depth=100))
            latched = QoSProfile(depth=1, durability=QoSDurabilityPolicy.TRANSIENT_LOCAL)
            self.tf_static_pub = node.create_publisher(TFMessage, '/tf_static', latched)
            self.tf_static_pub.publish(TFMessage(transforms=self._transforms(task.frames()[1], self._stamp())))
        # the task's facts, latched: the learner's nodes read their action count, shapes and encodings here
        self.spec_pub = publish_task_spec(node, task.spec(), at + 'task_spec')
        # reset, step and set_state change the task: a retried request (its reply was lost) is answered from
        # the cache, not applied twice; get_state only reads. One cache per service: a request_id that a client
        # reused on another service must not get that service's reply (a Reset.Response handed to the Step
        # service makes rclpy's send_response raise TypeError in the executor, and the node died of it)
        self.replies = {name: ReplyCache() for name in ('reset', 'step', 'set_state')}
        log = node.get_logger()
        node.create_service(Reset, at + 'reset', guarded(log, self._reset, self.replies['reset']))
        node.create_service(Step, at + 'step', guarded(log, self._step, self.replies['step']))
        node.create_service(SetState, at + 'set_state', guarded(log, self._set_state, self.replies['set_state']))
        node.create_service(GetState, at + 'get_state', guarded(log, self._get_state))
        self.latest_action = None
        if free_run:
            node.create_subscription(Action, at + 'action', self._on_action, 10)

    # ----------------------------------------------------------------------------- services
    def _stamp(self):
        if self.sim_stamps:
            sec, nanosec = self.clock.sec_nanosec()
            return Time(sec=sec, nanosec=nanosec)
        return self.node.get_clock().now().to_msg()

    @staticmethod
    def _transforms(frames, stamp):
        from geometry_msgs.msg import TransformStamped
        out = []
        for f in frames:
            t = TransformStamped()
            t.header.stamp, t.header.frame_id, t.child_frame_id = stamp, f.parent, f.child
            t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = f.translation
            (t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z,
             t.transform.rotation.w) = f.rotation
            out.append(t)
        return out

    def _observation(self, obs):
        stamp = self._stamp()
        msg = ros_convert.observation_msg(obs, self.encoding, stamp, self.frame_id)
        # topics cost a serialisation each per step: skipped while nobody listens (lock-step training)
        if self.image_pub.get_subscription_count():
            self.image_pub.publish(msg.image)
        if self.camera_info is not None and self.info_pub.get_subscription_count():
            self.info_pub.publish(CameraInfo(header=msg.image.header, **self.camera_info))
        if self.tf_pub is not None and self.tf_pub.get_subscription_count():
            self.tf_pub.publish(self.TFMessage(transforms=self._transforms(self.task.frames()[0], stamp)))
        if self.has_joints and self.joint_pub.get_subscription_count():  # no state copy when unheard
            joints = ros_convert.state_to_msg(self.task.get_state(), stamp).joints
            joints.header.stamp = stamp
            self.joint_pub.publish(joints)
        return msg

    def _reset(self, request, response):
        obs = self.task.reset(int(request.seed) if request.use_seed else None)
        response.observation = self._observation(obs)
        response.state = ros_convert.state_to_msg(self.task.get_state(), self._stamp())
        response.success = True
        return response

    def _action(self, action: Action) -> int:
        if action.continuous:
            raise ValueError(f'{self.task.name} takes discrete actions; got {len(action.continuous)} continuous '
                             f'values')
        return self.task.action_spec.check(int(action.discrete))

    def _step(self, request, response):
        self.step_into(self._action(request.action), response)
        response.success = True
        return response

    def check_action(self, action: Action) -> int:
        """The discrete action index of `action`, or ValueError naming the problem (nothing changes)."""
        return self._action(action)

    def step_into(self, action: int, out):
        """Step with a checked action (`check_action`) and fill `out` (a Step response or a trl_msgs/StepResult:
        observation, reward, terminated, truncated); the node's ~/step_batch steps its environments with it."""
        result = self.task.step(action)
        if self.ticks:
            self.clock.tick()  # before the observation: its stamp is the time after the step
        out.observation = self._observation(result.observation)
        out.reward = ros_convert.reward_msg(result.reward_terms)
        out.terminated, out.truncated = bool(result.terminated), bool(result.truncated)
        return out

    def _set_state(self, request, response):
        obs = self.task.set_state(ros_convert.state_from_msg(request.state))
        response.observation = self._observation(obs)
        response.success = True
        return response

    def _get_state(self, request, response):
        response.state = ros_convert.state_to_msg(self.task.get_state(), self._stamp())
        response.success = True
        return response

    # ----------------------------------------------------------------------------- free run
    def _on_action(self, msg: Action):
        try:
            self.latest_action = self._action(msg)
        except ValueError as exc:
            self.node.get_logger().warning(f'ignored action: {exc}')

    def free_run_tick(self):
        if self.latest_action is None:
            return  # a driver holds still until it is told what to do
        result = self.task.step(self.latest_action)
        self._observation(result.observation)
        if result.terminated or result.truncated:
            self.task.reset()
