"""Helpers for tests that run ROS 2 nodes in separate OS processes."""
import contextlib
import os
import pathlib
import signal
import subprocess
import sys
import time

REPO = pathlib.Path(__file__).resolve().parents[2]


def start_process(args, log_path=None, env=None):
    """Start a child in its own process group (so a test can stop it and all it started)."""
    out = open(log_path, 'w') if log_path else subprocess.DEVNULL
    return subprocess.Popen(args, stdout=out, stderr=subprocess.STDOUT, env=env or os.environ.copy(),
                            start_new_session=True)


def stop_process(proc, timeout=10.0):
    """SIGINT (what Ctrl-C sends), then SIGKILL if it does not stop. Returns the exit code."""
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            return proc.wait(timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            return proc.wait(timeout)
    return proc.returncode


def call_service(node, executor, client, request, timeout=10.0, retry_s=2.0):
    """call_async + spin_once: the fast pattern (spin_until_future_complete is ~20x slower).

    Like the project's own clients (trl_common.ros.service_link), a request that carries a request_id is sent
    again every `retry_s` with the same id until it is answered: under load Fast DDS can drop the reply to a
    client's first call (the server waits 100 ms for the client's reply reader, then gives up: ros2/rmw_fastrtps
    #390, #467), and the server answers a repeat from its reply cache, not applying it twice. A request_id of 0
    (none) is replaced by a fresh one so that it can be retried. GetState only reads, so it is retried as is; any
    other request is sent once."""
    from trl_common.ros.service_link import new_request_id
    retried = hasattr(request, 'request_id') or type(request).__name__ == 'GetState_Request'
    if hasattr(request, 'request_id') and request.request_id == 0:
        request.request_id = new_request_id()
    future = client.call_async(request)
    deadline = time.monotonic() + timeout
    resend = time.monotonic() + retry_s
    while not future.done():
        now = time.monotonic()
        if now > deadline:
            raise TimeoutError(f'no answer from {client.srv_name} within {timeout} s')
        if retried and now > resend:
            client.remove_pending_request(future)
            future = client.call_async(request)
            resend = now + retry_s
        executor.spin_once(timeout_sec=0.05)
    return future.result()


@contextlib.contextmanager
def ros_client(name):
    """A node and an executor in a context of their own, shut down afterwards (one per test)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    context = rclpy.Context()
    rclpy.init(context=context)
    node = executor = None
    try:
        node = rclpy.create_node(name, context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        yield node, executor
    finally:
        # Entities are destroyed while the context is alive: left to the garbage collector after shutdown, a
        # Fast DDS reader's timers can deadlock in ~TimedEvent (seen once, hanging a later test's process).
        if executor is not None:
            executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.shutdown(context=context)


def python():
    return sys.executable
