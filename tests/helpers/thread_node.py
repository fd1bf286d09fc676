"""A ROS node that serves in a thread of the test's own process, in a context of its own: the base of the tests'
stand-in servers (helpers.stub_driver.StubDriver, the lossy server of test_multi_client_loss)."""
import threading

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions


class ThreadNode:
    def __init__(self, node_name: str, namespace: str = ''):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(node_name, context=self.context, namespace=namespace)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._stop = threading.Event()
        self.thread = None

    def start(self, thread_name: str) -> None:
        """Serve from now on (after the services are created)."""
        self.thread = threading.Thread(target=self._spin, name=thread_name, daemon=True)
        self.thread.start()

    def _spin(self):
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.05)

    def close(self):
        self._stop.set()
        if self.thread is not None:
            self.thread.join(timeout=10)
            assert not self.thread.is_alive(), f'the {self.thread.name} thread did not stop'
        self.executor.shutdown()
        self.node.destroy_node()  # before its context (Fast DDS teardown, see helpers.ros_proc.ros_client)
        rclpy.shutdown(context=self.context)
