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
import sys

from rclpy.node import Node

from trl_common.ros.node_runtime import declare_config, run_node
from trl_common.ros.task_spec import publish_task_spec
from trl_sim.ros.env_server import EnvServer
from trl_sim.sim_config import SimNodeConfig
from trl_sim.sim_envs import env_namespaces, make_envs


class SimNode(Node):
    def __init__(self):
        super().__init__('sim_node')
        # read-only, described: read once, at start; `ros2 param set` is refused, not silently ignored
        self.config = declare_config(self, SimNodeConfig).validate()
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
