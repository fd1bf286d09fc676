"""The launcher's wait for external drivers (`trl train --drivers external`): the ROS graph asked until every
driver serves the four services of the contract (docs/node_graph.md)."""
import time
from typing import Callable, List, Optional

SERVICES = ('reset', 'set_state', 'step', 'get_state')


def wait_for_drivers(prefixes: List[str], timeout_s: float, say: Callable[[str], None],
                     every_s: float = 2.0) -> Optional[str]:
    """None once every prefix serves SERVICES; else, after `timeout_s`, a line naming the missing services."""
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('trl_train_driver_wait', context=context)
    try:
        wanted = [f'{p.rstrip("/")}/{s}' for p in prefixes for s in SERVICES]
        start = last = time.monotonic()
        while True:
            served = {name for name, _ in node.get_service_names_and_types()}
            missing = [w for w in wanted if w not in served]
            if not missing:
                say(f'trl train: all {len(prefixes)} drivers are there')
                return None
            now = time.monotonic()
            if now - start > timeout_s:
                return ', '.join(missing[:4]) + (f' and {len(missing) - 4} more' if len(missing) > 4 else '')
            if now - last >= every_s:
                last = now
                there = sum(all(f'{p.rstrip("/")}/{s}' in served for s in SERVICES) for p in prefixes)
                say(f'[{now - start:5.0f} s] waiting for the drivers: {there} of {len(prefixes)} there; missing '
                    f'{missing[0]}')
            time.sleep(0.2)
    finally:
        node.destroy_node()
        context.try_shutdown()
