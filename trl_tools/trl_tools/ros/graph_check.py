"""Before `trl train` starts its nodes: is another training's node suite on this ROS domain already? Two
trainings on one domain answer each other's calls (the same /trl names: one's workers would report to the
other's curriculum), so the second is refused, naming the nodes it found and what to do."""
import os
import time
from typing import List

SUITE = ('/trl/policy_node', '/trl/curriculum_node', '/trl/tendency_node')


def running_suite(discovery_s: float = 1.0, answer_s: float = 2.0) -> List[str]:
    """The SUITE nodes up on this domain: in the graph after `discovery_s` of listening (DDS discovery on this
    machine's loopback profile takes well under a second) AND answering their parameter service within
    `answer_s`. The answer matters: a node killed a moment ago (SIGKILL, OOM) stays in the graph until its DDS
    lease runs out, and a `trl train --resume` right after the crash must not be refused for it."""
    import rclpy
    from rcl_interfaces.srv import ListParameters
    from rclpy.executors import SingleThreadedExecutor
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('trl_train_graph_check', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        found, deadline = set(), time.monotonic() + discovery_s
        while time.monotonic() < deadline:
            names = {f'{ns.rstrip("/")}/{name}' for name, ns in node.get_node_names_and_namespaces()}
            found |= names & set(SUITE)
            executor.spin_once(timeout_sec=0.1)
        if not found:
            return []
        clients = {name: node.create_client(ListParameters, f'{name}/list_parameters') for name in found}
        answered, calls, deadline = set(), {}, time.monotonic() + answer_s
        while time.monotonic() < deadline and len(answered) < len(clients):
            for name, client in clients.items():
                # a request sent before the client matched the service is lost: send once it is ready
                if name not in calls and client.service_is_ready():
                    calls[name] = client.call_async(ListParameters.Request(depth=1))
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
