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


def guarded(logger, handler):
    """Wrap a service handler: a ValueError becomes success = false with its message; any other exception is
    logged and reported the same way. The node never dies of a request."""
    def callback(request, response):
        try:
            return handler(request, response)
        except ValueError as exc:
            response.success, response.message = False, str(exc)
        except Exception as exc:  # a bug must not take the node down: report it
            logger.error(f'{handler.__name__}: {type(exc).__name__}: {exc}')
            response.success, response.message = False, f'internal error: {type(exc).__name__}: {exc}'
        return response
    return callback


def run_node(name: str, make_node, usage: str, args=None, refusals=(ValueError,),
             on_close=None) -> int:
    """The whole life of a trl-ros executable: --help, init, spin until Ctrl-C or SIGTERM, clean shutdown.
    A refusal while constructing (an invalid parameter) prints one line naming it and exits 2."""
    import sys
    if args is None and ('-h' in sys.argv[1:] or '--help' in sys.argv[1:]):
        print(usage)
        return 0
    rclpy.init(args=args)
    node = None
    try:
        node = make_node()
        spin_until_stopped(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except refusals as exc:
        print(f'{name}: {exc}', file=sys.stderr)
        return 2
    finally:
        if node is not None:
            if on_close is not None:
                on_close(node)
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
