"""trl_msgs/TaskSpec on a driver's latched `~/task_spec` topic: published by drivers, read by the learner's nodes.

Transient local with depth 1, as PhaseStatus: a node that starts later still gets the one message.
"""
import time

from trl_common.ros.service_link import ServiceError
from trl_common.task_types import TaskSpec


def qos():
    from trl_common.ros.node_runtime import latched_qos
    return latched_qos()


def spec_to_msg(spec: TaskSpec):
    from trl_msgs.msg import TaskSpec as TaskSpecMsg
    return TaskSpecMsg(name=spec.name, num_actions=spec.num_actions, action_names=list(spec.action_names),
                       observation_shape=[int(v) for v in spec.observation_shape],
                       image_encoding=spec.image_encoding, observation_encoding=spec.observation_encoding,
                       max_steps=spec.max_steps, episode_counters=list(spec.episode_counters))


def spec_from_msg(msg) -> TaskSpec:
    """ValueError naming the field when the fields disagree (a driver's spec is input like any other)."""
    return TaskSpec(msg.name, int(msg.num_actions), tuple(msg.action_names),
                    tuple(int(v) for v in msg.observation_shape), msg.image_encoding, msg.observation_encoding,
                    int(msg.max_steps), tuple(msg.episode_counters)).check()


def publish_task_spec(node, spec: TaskSpec, topic: str = '~/task_spec'):
    """Latch `spec` on `topic` (keep the returned publisher alive as long as the node)."""
    from trl_msgs.msg import TaskSpec as TaskSpecMsg
    publisher = node.create_publisher(TaskSpecMsg, topic, qos())
    publisher.publish(spec_to_msg(spec.check()))
    return publisher


def receive_task_spec(node, executor, topic: str, timeout_s: float, should_stop=None) -> TaskSpec:
    """Wait up to timeout_s for the spec latched on `topic` (spinning `executor`, which holds `node`). None
    within timeout_s: ServiceError naming the topic (the driver is not up, like a missing service); a malformed
    one: ValueError naming the topic and the field. `should_stop()` true while waiting: node_runtime.StopRequested
    (a node stopped while its driver is not up stops at once instead of after timeout_s)."""
    from trl_msgs.msg import TaskSpec as TaskSpecMsg
    got = []
    subscription = node.create_subscription(TaskSpecMsg, topic, got.append, qos())
    try:
        deadline = time.monotonic() + timeout_s
        while not got and time.monotonic() < deadline:
            if should_stop is not None and should_stop():
                from trl_common.ros.node_runtime import StopRequested
                raise StopRequested(f'stopped while waiting for {topic}')
            executor.spin_once(timeout_sec=0.05)
    finally:
        node.destroy_subscription(subscription)
    if not got:
        raise ServiceError(f'{topic}: no task spec within {timeout_s} s (is the driver up, and does it publish '
                           f'trl_msgs/TaskSpec there?)')
    try:
        return spec_from_msg(got[-1])
    except ValueError as exc:
        raise ValueError(f'{topic}: {exc}') from exc


def receive_task_spec_on(node, topic: str, timeout_s: float) -> TaskSpec:
    """receive_task_spec for a node not spun yet (in its constructor), with an executor of its own meanwhile."""
    from rclpy.executors import SingleThreadedExecutor
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    try:
        return receive_task_spec(node, executor, topic, timeout_s)
    finally:
        executor.remove_node(node)
        executor.shutdown()
