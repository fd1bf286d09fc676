"""grid_driver: a complete robot driver for trl-ros, written from docs/node_graph.md alone (it imports
trl_msgs and trl_common, the contract, and nothing of trl_sim). Copy it and replace GridRobot by your robot.

    ros2 run trl_driver_template grid_driver --ros-args -r __ns:=/robot0 -p max_steps:=60

Serves, under its node name (/robot0/driver with the namespace above):
- ~/reset (trl_msgs/Reset): the task start; ~/step (Step): one action, reward terms {task}, terminated /
  truncated kept apart; ~/set_state (SetState): place the robot at a state or refuse (success = false, a
  message, nothing moved); ~/get_state (GetState): the complete state. A request whose request_id was answered
  recently is answered again from memory (a retry after a lost reply), never acted on twice.
- ~/task_spec (trl_msgs/TaskSpec, latched): the action count, image shape and encodings, the step limit: the
  learner's nodes read them here.
Every state it reports carries `frame_id` (the learner sends states back in the same frame).
"""
import sys

from trl_common.reply_cache import ReplyCache
from trl_common.ros import convert
from trl_common.ros.node_runtime import guarded, run_node
from trl_common.ros.task_spec import publish_task_spec
from trl_common.task_types import TaskSpec, TaskState
from trl_driver_template.grid_world import ACTION_NAMES, COUNTER, DEFAULT_LAYOUT, VIEW, GridRobot


class GridDriver:
    def __init__(self):
        import rclpy
        from rcl_interfaces.msg import ParameterDescriptor
        from trl_msgs.srv import GetState, Reset, SetState, Step
        self.node = self.ros_node = rclpy.create_node('driver')  # ros_node: what run_node spins
        p = self.node.declare_parameter
        layout = p('layout', list(DEFAULT_LAYOUT), ParameterDescriptor(
            description="rows of '.' free, '#' wall, 'S' task start, 'G' goal")).value
        max_steps = p('max_steps', 60, ParameterDescriptor(description='steps before an episode is truncated')).value
        self.frame_id = p('frame_id', 'grid', ParameterDescriptor(description='frame of the states')).value
        self.robot = GridRobot(layout, max_steps)  # a bad layout: ValueError, the node exits 2 naming it
        self.spec = TaskSpec('grid_robot', len(ACTION_NAMES), ACTION_NAMES, (VIEW, VIEW), 'mono8', 'mono8',
                             self.robot.max_steps, episode_counters=(COUNTER,)).check()
        self.spec_pub = publish_task_spec(self.node, self.spec)
        log = self.node.get_logger()
        self.node.create_service(Reset, '~/reset', guarded(log, self._reset, ReplyCache()))
        self.node.create_service(Step, '~/step', guarded(log, self._step, ReplyCache()))
        self.node.create_service(SetState, '~/set_state', guarded(log, self._set_state, ReplyCache()))
        self.node.create_service(GetState, '~/get_state', guarded(log, self._get_state))

    def _state_msg(self):
        joints, positions, extras, values = self.robot.get_state()
        state = TaskState(joint_names=joints, joint_positions=positions, joint_velocities=[0.0] * len(joints),
                          extra_names=extras, extra_values=values)
        return convert.state_to_msg(state, self.node.get_clock().now().to_msg(), self.frame_id)

    def _observation(self, image):
        return convert.observation_msg(image, 'mono8', self.node.get_clock().now().to_msg(), 'camera')

    def _reset(self, request, response):
        response.observation = self._observation(self.robot.reset())
        response.state = self._state_msg()
        response.success = True
        return response

    def _step(self, request, response):
        if request.action.continuous:
            raise ValueError(f'this robot takes discrete actions; got {len(request.action.continuous)} continuous')
        image, reward, terminated, truncated = self.robot.step(int(request.action.discrete))
        response.observation = self._observation(image)
        response.reward = convert.reward_msg({'task': reward})
        response.terminated, response.truncated = terminated, truncated
        response.success = True
        return response

    def _set_state(self, request, response):
        s = request.state
        if s.object_names:
            raise ValueError(f'objects {list(s.object_names)}: this robot has none')
        response.observation = self._observation(self.robot.set_state(
            list(s.joints.name), list(s.joints.position), list(s.extra_names), list(s.extra_values)))
        response.success = True
        return response

    def _get_state(self, request, response):
        response.state = self._state_msg()
        response.success = True
        return response


def main(args=None) -> int:
    usage = 'usage: grid_driver [--ros-args -r __ns:=/robot0 -p max_steps:=60 -p layout:=[...]]\n\n' + __doc__
    return run_node('grid_driver', GridDriver, usage, args)


if __name__ == '__main__':
    sys.exit(main())
