"""Before `trl train` starts its nodes: is another training's node suite on this ROS domain already? Two
trainings on one domain answer each other's calls (the same /trl names: one's workers would report to the
other's curriculum), so the second is refused, naming the nodes it found and what to do."""
import os
import time
from typing import List

SUITE = ('/trl/policy_node', '/trl/curriculum_node', '/trl/tendency_node')


def running_suite(discovery_s: float = 3.5, answer_s: float = 4.0) -> List[str]:
    """The SUITE nodes up on this domain: in the graph after `discovery_s` of listening AND answering their
    parameter service within `answer_s` more. The answer matters: a node killed a moment ago (SIGKILL, OOM)
    stays in the graph until its DDS lease runs out, and a `trl train --resume` right after the crash must not be
    refused for it. The clients are made first, so that they match the services while the graph is listened to
    (a request sent before its client matched the service is lost). `discovery_s` is longer than Fast DDS's
    participant announcement period (3 s): a new participant's first announcements can go unanswered on a loaded
    machine (measured here: 1 of 6 checks after 2 s missed a running node), and the next round then finds it."""
    import rclpy
    from rcl_interfaces.srv import ListParameters
    from rclpy.executors import SingleThreadedExecutor
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('trl_train_graph_check', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        clients = {name: node.create_client(ListParameters, f'{name}/list_parameters') for name in SUITE}
        found, deadline = set(), time.monotonic() + discovery_s
        while time.monotonic() < deadline:
            found |= {f'{ns.rstrip("/")}/{n}' for n, ns in node.get_node_names_and_namespaces()} & set(SUITE)
            executor.spin_once(timeout_sec=0.05)
        answered, calls, deadline = set(), {}, time.monotonic() + answer_s
        while found - answered and time.monotonic() < deadline:
            for name in found - answered:
                if name not in calls and clients[name].service_is_ready():
                    calls[name] = clients[name].call_async(ListParameters.Request(depth=1))
                if name in calls and calls[name].done():
                    answered.add(name)
            executor.spin_once(timeout_sec=0.05)
        return [n for n in SUITE if n in answered]
    finally:
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()


def refusal(found: List[str]) -> str:
    domain = os.environ.get('ROS_DOMAIN_ID', '0') or '0'
    return (f'another training runs on ROS domain {domain} ({", ".join(found)} up): its nodes would answer this '
            f'run\'s calls. Give this run a domain of its own (export ROS_DOMAIN_ID=N, N in 0-101) or stop the '
            f'other one first')
