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
  ~/image_raw (sensor_msgs/Image) after every reset, step or set_state, and for tasks with a camera model
  (MuJoCo) ~/camera_info (sensor_msgs/CameraInfo), for tasks with joints joint_states (sensor_msgs/JointState;
  in the node's namespace, where robot_state_publisher listens): a maze advertises neither; ~/image_raw and
  ~/camera_info offer the sensor-data QoS (best effort, keep last 5; -p image_qos:=reliable for reliable):
  subscribe with qos_profile_sensor_data, or best effort;
  camera_info (MuJoCo tasks) has K, R, P from the camera's fovy and the image size (trl_sim.camera_model),
  plumb_bob with zero distortion, frame camera_optical_frame;
  /clock (rosgraph_msgs/Clock, lockstep mode, -p clock:=true): 0 at start, plus the task's control period per
  step of environment 0; with use_sim_time:=true the node's stamps are that time (free-run mode refuses it);
  /tf, /tf_static (MuJoCo tasks, environment 0, -p tf:=true): world -> base_link -> end_effector, base_link ->
  camera_link -> camera_optical_frame (trl_sim.task_frames);
  ~/action (trl_msgs/Action, subscribed) in free-run mode, where the node steps at `rate_hz` with the latest
  action, like a driver's control loop, and starts a new episode when one ends.
With -p envs:=E (E > 1) the node hosts E environments of the task, environment k with all of the above under
~/env<k>/ (~/env0/step, ~/env0/task_spec, ...) and its own task object, reset seed and reply caches; the task
spec is latched on ~/task_spec as well (trl_sim.sim_envs), and the node also serves
  ~/step_batch  trl_msgs/srv/StepBatch  one call steps the named environments (envs[i] takes actions[i]): a
                learner with E lanes on this node makes one round trip per step instead of E. The whole batch is
                checked before any environment steps; a malformed one is refused and changes nothing.
With one environment there is no ~/step_batch (nothing to batch; the node is then exactly a robot driver).
The node only translates messages; the task logic is trl_sim's pure core.
"""
import sys

from builtin_interfaces.msg import Time
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock

from trl_msgs.msg import StepResult
from trl_msgs.srv import StepBatch

from trl_common.reply_cache import ReplyCache
from trl_common.ros.node_runtime import declare_config, guarded, run_node
from trl_common.ros.task_spec import publish_task_spec
from trl_sim.ros.env_server import EnvServer
from trl_sim.sim_clock import SimClock
from trl_sim.sim_config import SimNodeConfig
from trl_sim.sim_envs import env_namespaces, make_envs


class SimNode(Node):
    def __init__(self):
        super().__init__('sim_node')
        # read-only, described: read once, at start; `ros2 param set` is refused, not silently ignored
        self.config = declare_config(self, SimNodeConfig).validate()
        cfg = self.config
        use_sim_time = bool(self.get_parameter('use_sim_time').value)
        cfg.check_sim_time(use_sim_time)
        free_run = cfg.mode == 'free_run'
        tasks = make_envs(cfg)
        self.clock = None
        if cfg.clock and not free_run:  # sim time: environment 0's steps (trl_sim.sim_clock)
            clock_pub = self.create_publisher(Clock, '/clock', QoSProfile(depth=1))
            self.clock = SimClock(tasks[0].control_period_s,
                                  lambda ns: clock_pub.publish(Clock(clock=Time(sec=ns // 10**9, nanosec=ns % 10**9))))
            self.clock.publish(0)
        # envs > 1: the node's own ~/task_spec too (all its environments run one task), for the nodes that
        # follow the node rather than one environment (the tendency node's task_spec)
        self.envs = [EnvServer(self, task, ns, cfg.frame_id, free_run, clock=self.clock, ticks=k == 0,
                               sim_stamps=use_sim_time, frames=cfg.tf and k == 0, image_qos=cfg.image_qos)
                     for k, (task, ns) in enumerate(zip(tasks, env_namespaces(cfg.envs)))]
        if cfg.envs > 1:
            self.spec_pub = publish_task_spec(self, self.envs[0].task.spec())
            self.batches = 0  # ~/step_batch calls that stepped (the first is logged: a learner batches its lanes)
            self.create_service(StepBatch, '~/step_batch',
                                guarded(self.get_logger(), self._step_batch, ReplyCache()))
        if free_run:
            self.create_timer(1.0 / cfg.rate_hz, self._free_run_tick)
        where = f'{cfg.envs} environments under ~/env0 .. ~/env{cfg.envs - 1}' if cfg.envs > 1 else 'one environment'
        self.get_logger().info(f'{self.envs[0].task.name} ready ({cfg.mode}, {where})')

    def _step_batch(self, request, response):
        """Every entry checked before any environment steps: a refusal changes nothing."""
        envs, actions = [int(k) for k in request.envs], list(request.actions)
        response.environments = len(self.envs)
        if len(envs) != len(actions):
            raise ValueError(f'step_batch: {len(envs)} envs but {len(actions)} actions (one action per env)')
        checked = {}  # env -> its action index, in the request's order
        for k, action in zip(envs, actions):
            if not 0 <= k < len(self.envs):
                raise ValueError(f'step_batch: env {k} out of range (this node hosts envs 0 .. {len(self.envs) - 1})')
            if k in checked:
                raise ValueError(f'step_batch: env {k} named twice')
            try:
                checked[k] = self.envs[k].check_action(action)
            except ValueError as exc:
                raise ValueError(f'step_batch: env {k}: {exc}') from None
        results = []
        for k, a in checked.items():
            try:
                results.append(self.envs[k].step_into(a, StepResult()))
            except Exception as exc:  # a fault after the checks (not a bad request): name the environment
                raise RuntimeError(f'step_batch: env {k}: {type(exc).__name__}: {exc} (envs before it in the '
                                   f'batch have stepped)') from exc
        response.results = results
        response.success = True
        self.batches += bool(envs)  # an empty batch (a learner's probe) steps nothing
        if envs and self.batches == 1:
            self.get_logger().info(f'first ~/step_batch served: envs {envs}')
        return response

    def _free_run_tick(self):
        for env in self.envs:
            env.free_run_tick()


def main(args=None):
    usage = ('usage: sim_node [--ros-args -p task:=maze40 -p mode:=lockstep|free_run -p rate_hz:=20 '
             '-p seed:=-1 -p max_steps:=0 -p envs:=1 -p clock:=true -p tf:=true -p image_qos:=sensor_data]\n'
             + __doc__.split('\n\n')[1])
    return run_node('sim_node', SimNode, usage, args)


if __name__ == '__main__':
    sys.exit(main())
