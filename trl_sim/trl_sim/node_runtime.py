"""Running a node until Ctrl-C or SIGTERM, for every trl-ros executable.

rclpy handles SIGINT itself, but a plain Python SIGTERM handler never runs while rclpy.spin() blocks in C, so a
node would ignore `kill` (and launchers that stop children with SIGTERM). We spin in short slices instead and let
SIGTERM set a flag; 0.1 s slices cost nothing measurable against the services' own work.
"""
import signal
import threading

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor


def spin_until_stopped(node, slice_s: float = 0.1) -> None:
    stop = threading.Event()
    previous = signal.signal(signal.SIGTERM, lambda *_: stop.set())
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    try:
        while not stop.is_set() and rclpy.ok(context=node.context):
            executor.spin_once(timeout_sec=slice_s)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        signal.signal(signal.SIGTERM, previous)
        executor.remove_node(node)
        executor.shutdown()
