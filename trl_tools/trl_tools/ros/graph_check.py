"""Before `trl train` starts its nodes: is another training's node suite on this ROS domain already? Two
trainings on one domain answer each other's calls (the same /trl names: one's workers would report to the
other's curriculum), so the second is refused, naming the nodes it found and what to do."""
import os
import time
from typing import List

SUITE = ('/trl/policy_node', '/trl/curriculum_node', '/trl/tendency_node')


def running_suite(discovery_s: float = 1.0) -> List[str]:
    """The SUITE nodes already in the graph, after `discovery_s` of listening (DDS discovery on this machine's
    loopback profile takes well under a second)."""
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('trl_train_graph_check', context=context)
    try:
        found, deadline = set(), time.monotonic() + discovery_s
        while time.monotonic() < deadline:
            names = {f'{ns.rstrip("/")}/{name}' for name, ns in node.get_node_names_and_namespaces()}
            found |= names & set(SUITE)
            time.sleep(0.1)
        return [n for n in SUITE if n in found]
    finally:
        node.destroy_node()
        context.try_shutdown()


def refusal(found: List[str]) -> str:
    domain = os.environ.get('ROS_DOMAIN_ID', '0') or '0'
    return (f'another training runs on ROS domain {domain} ({", ".join(found)} up): its nodes would answer this '
            f'run\'s calls. Give this run a domain of its own (export ROS_DOMAIN_ID=N, N in 0-101) or stop the '
            f'other one first')
