"""sim_node: serves a trl_sim task over ROS 2 the way a robot driver would.

    ros2 run trl_sim sim_node --ros-args -p task:=maze40 -r __ns:=/worker0

Services (all answer bad input with success = false and a message naming the problem; the task state is then
unchanged and the node stays up; a reset, step or set_state whose request_id was answered recently is answered
again from memory, not applied twice):
  ~/reset      trl_msgs/srv/Reset       new episode at the task start (optionally seeded)
  ~/step       trl_msgs/srv/Step        lock-step: one action in; observation, reward terms, terminated, truncated out
  ~/set_state  trl_msgs/srv/SetState    reset to an arbitrary state (paper Assumption 1)
  ~/get_state  trl_msgs/srv/GetState    the full resettable state
Topics:
  ~/task_spec (trl_msgs/TaskSpec, latched): the task's action count, observation shape and encodings, step limit;
  ~/image_raw (sensor_msgs/Image), ~/camera_info (sensor_msgs/CameraInfo) after every reset, step or set_state;
  ~/joint_states (sensor_msgs/JointState) for tasks with joints;
  ~/action (trl_msgs/Action, subscribed) in free-run mode, where the node steps at `rate_hz` with the latest
  action, like a driver's control loop, and starts a new episode when one ends.
With -p envs:=E (E > 1) the node hosts E environments of the task, environment k with all of the above under
~/env<k>/ (~/env0/step, ~/env0/task_spec, ...) and its own task object, reset seed and reply caches; the task
spec is latched on ~/task_spec as well (trl_sim.sim_envs).
The node only translates messages; the task logic is trl_sim's pure core.
"""
import dataclasses
import sys

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo, Image, JointState
from trl_msgs.msg import Action
from trl_msgs.srv import GetState, Reset, SetState, Step

from trl_common.ros import convert as ros_convert
from trl_common.ros.node_runtime import guarded, run_node
from trl_common.reply_cache import ReplyCache
from trl_common.ros.task_spec import publish_task_spec
from trl_sim.sim_config import SimNodeConfig
from trl_sim.sim_envs import env_namespaces, make_envs


class EnvServer:
    """One environment's services and topics under `ns` below the node ('' : the node's own name)."""

    def __init__(self, node: Node, task, ns: str, frame_id: str, free_run: bool):
        self.node, self.task, self.frame_id = node, task, frame_id
        self.encoding = task.observation_spec.encoding
        self.has_joints = bool(task.get_state().joint_names)
        at = f'~/{ns}/' if ns else '~/'
        self.image_pub = node.create_publisher(Image, at + 'image_raw', 10)
        self.info_pub = node.create_publisher(CameraInfo, at + 'camera_info', 10)
        self.joint_pub = node.create_publisher(JointState, at + 'joint_states', 10)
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
        return self.node.get_clock().now().to_msg()

    def _observation(self, obs):
        stamp = self._stamp()
        msg = ros_convert.observation_msg(obs, self.encoding, stamp, self.frame_id)
        # topics cost a serialisation each per step: skipped while nobody listens (lock-step training)
        if self.image_pub.get_subscription_count():
            self.image_pub.publish(msg.image)
        if self.info_pub.get_subscription_count():
            info = CameraInfo()
            info.header = msg.image.header
            info.height, info.width = msg.image.height, msg.image.width
            self.info_pub.publish(info)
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
        result = self.task.step(self._action(request.action))
        response.observation = self._observation(result.observation)
        response.reward = ros_convert.reward_msg(result.reward_terms)
        response.terminated, response.truncated = bool(result.terminated), bool(result.truncated)
        response.success = True
        return response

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


class SimNode(Node):
    def __init__(self):
        super().__init__('sim_node')
        defaults = SimNodeConfig()
        values = {}
        for field in dataclasses.fields(SimNodeConfig):
            # read-only: read once, at start; `ros2 param set` is refused, not silently ignored
            desc = ParameterDescriptor(description=SimNodeConfig.DESCRIPTIONS[field.name], read_only=True)
            values[field.name] = self.declare_parameter(field.name, getattr(defaults, field.name), desc).value
        self.config = SimNodeConfig(**values).validate()
        cfg = self.config
        free_run = cfg.mode == 'free_run'
        # envs > 1: the node's own ~/task_spec too (all its environments run one task), for the nodes that
        # follow the node rather than one environment (the tendency node's task_spec)
        self.envs = [EnvServer(self, task, ns, cfg.frame_id, free_run)
                     for task, ns in zip(make_envs(cfg), env_namespaces(cfg.envs))]
        if cfg.envs > 1:
            self.spec_pub = publish_task_spec(self, self.envs[0].task.spec())
        if free_run:
            self.create_timer(1.0 / cfg.rate_hz, self._free_run_tick)
        where = f'{cfg.envs} environments under ~/env0 .. ~/env{cfg.envs - 1}' if cfg.envs > 1 else 'one environment'
        self.get_logger().info(f'{self.envs[0].task.name} ready ({cfg.mode}, {where})')

    def _free_run_tick(self):
        for env in self.envs:
            env.free_run_tick()


def main(args=None):
    usage = ('usage: sim_node [--ros-args -p task:=maze40 -p mode:=lockstep|free_run -p rate_hz:=20 '
             '-p seed:=-1 -p max_steps:=0 -p frame_id:=camera -p envs:=1]\n' + __doc__.split('\n\n')[1])
    return run_node('sim_node', SimNode, usage, args)


if __name__ == '__main__':
    sys.exit(main())
