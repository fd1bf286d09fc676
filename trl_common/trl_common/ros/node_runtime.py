"""Running a node until Ctrl-C or SIGTERM, for every trl-ros executable.

rclpy handles SIGINT itself, but a plain Python SIGTERM handler never runs while rclpy.spin() blocks in C, so a
node would ignore `kill` (and launchers that stop children with SIGTERM). We spin in short slices instead and let
SIGTERM set a flag; 0.1 s slices cost nothing measurable against the services' own work.
"""
import signal
import threading

import rclpy
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor, SingleThreadedExecutor

from trl_common.early_stop import STOP_SIGNALS
from trl_common.typed_params import coerce, field_docs


def spin_until_stopped(node, slice_s: float = 0.1, threads: int = 1) -> None:
    """`threads` > 1: a multi-threaded executor, so callbacks of different callback groups run side by side
    (the tendency node hints while it trains)."""
    stop = threading.Event()
    previous = signal.signal(signal.SIGTERM, lambda *_: stop.set())
    executor = (SingleThreadedExecutor(context=node.context) if threads <= 1
                else MultiThreadedExecutor(num_threads=threads, context=node.context))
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


MESSAGE_LIMIT = 300
"""Longest refusal message (characters): a message quotes at most ~200 characters of the request, so a hostile
request cannot make the node echo megabytes back."""


def clip(text: str, limit: int = MESSAGE_LIMIT) -> str:
    text = str(text)
    return text if len(text) <= limit else text[:limit - 15] + ' ... (clipped)'


def guarded(logger, handler, cache=None):
    """Wrap a service handler: a ValueError becomes success = false with its message; any other exception is
    logged and reported the same way. The node never dies of a request. Messages are clipped (MESSAGE_LIMIT).
    With a `cache` (reply_cache.ReplyCache), a request whose request_id was answered recently gets that answer
    again and is not acted on twice; refusals are cached too (the retry of a refused request is refused alike)."""
    def callback(request, response):
        request_id = int(getattr(request, 'request_id', 0)) if cache is not None else 0
        cached = cache.get(request_id) if request_id else None
        if cached is not None:
            return cached
        try:
            response = handler(request, response)
        except ValueError as exc:
            response.success, response.message = False, clip(exc)
        except Exception as exc:  # a bug must not take the node down: report it
            logger.error(clip(f'{handler.__name__}: {type(exc).__name__}: {exc}'))
            response.success, response.message = False, clip(f'internal error: {type(exc).__name__}: {exc}')
        if request_id:
            cache.put(request_id, response)
        return response
    return callback


class StopRequested(Exception):
    """Raised by a wait that saw the node's stop (Ctrl-C or SIGTERM) before it had anything to lose: run_working_node
    exits 0 on it."""


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def _hold_stops() -> None:
    """Until the node's own stop handling is in place, SIGINT and SIGTERM raise KeyboardInterrupt (a clean stop).
    rclpy.init's handlers, installed over these, call them after their own (so Ctrl-C still raises
    KeyboardInterrupt, and a SIGTERM now does too instead of leaving a wait to run out its timeout)."""
    for sig in STOP_SIGNALS:
        signal.signal(sig, _interrupt)


_MASK_NODES = []  # the node that holds the context's DDS participant from init on (see _init_rclpy)


def _shutdown() -> None:
    """rclpy.try_shutdown, for a context that rclpy's own signal handler may be shutting down at the same moment
    (its thread checks and shuts down as ours does: the loser's rcl_shutdown fails with 'already called')."""
    while _MASK_NODES:
        try:
            _MASK_NODES.pop().destroy_node()
        except Exception:  # the context is down already: so is the node
            pass
    try:
        rclpy.try_shutdown()
    except Exception as exc:  # rclpy's RCLError; the context is down either way
        if 'rcl_shutdown already called' not in str(exc):
            raise


def _init_rclpy(**kwargs) -> None:
    """rclpy.init, then a hidden node (`_trl_stop_mask`, no parameter services, no rosout) that makes the
    context's DDS participant and holds it, both with SIGINT and SIGTERM blocked: the middleware's threads
    inherit them blocked, so a stop always reaches the main thread. Why: a stop the kernel handed to a DDS thread
    only set Python's flag, and a main thread inside a blocking call (a sleep, a wait in C) did not see it until
    that call returned. The participant lives as long as one node of the context does (it is made again, with new
    threads, after the last one is destroyed), hence the node kept. A stop sent meanwhile is delivered when they
    are unblocked (KeyboardInterrupt, after init)."""
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    try:
        rclpy.init(**kwargs)
        _MASK_NODES.append(rclpy.create_node('_trl_stop_mask', start_parameter_services=False, enable_rosout=False))
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def run_node(name: str, make_node, usage: str, args=None, refusals=(ValueError,),
             on_close=None, threads: int = 1) -> int:
    """The whole life of a trl-ros executable: --help, init, spin until Ctrl-C or SIGTERM, clean shutdown.
    A refusal while constructing (an invalid parameter) prints one line naming it and exits 2."""
    import sys
    if args is None and ('-h' in sys.argv[1:] or '--help' in sys.argv[1:]):
        print(usage)
        return 0
    _hold_stops()
    try:
        _init_rclpy(args=args)
    except KeyboardInterrupt:  # stopped during init: nothing built yet
        _shutdown()
        return 0
    node = None
    try:
        node = make_node()
        # a node object may hold its rclpy node as `ros_node` (when a thread of its own needs the object)
        spin_until_stopped(getattr(node, 'ros_node', node), threads=threads)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except refusals as exc:
        print(f'{name}: {exc}', file=sys.stderr)
        return 2
    except Exception:
        # Ctrl-C or SIGTERM while the node was being built: rclpy's signal handler has shut the context down, and
        # the constructor's next call fails on it ("publisher's context is invalid"). That is a stop, not a crash.
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            if on_close is not None:
                on_close(node)
            getattr(node, 'ros_node', node).destroy_node()
        _shutdown()
    return 0


def run_working_node(name: str, make_node, work, usage: str, args=None) -> int:
    """The life of an executable whose main thread works (a training loop) while a thread of its own serves the
    node's parameter services: --help, init without rclpy's signal handlers, Ctrl-C and SIGTERM set `stop` (the
    work then ends cleanly), exit 2 with one line on a refusal (ValueError), exit 1 with one line on anything
    else (a dead peer), the spinner joined before the node is destroyed. `make_node()` returns an object with
    `node` (its rclpy node) and `stop` (a threading.Event); `work(obj)` returns the exit code."""
    import sys
    from rclpy.signals import SignalHandlerOptions
    if args is None and ('-h' in sys.argv[1:] or '--help' in sys.argv[1:]):
        print(usage)
        return 0
    # Until the object is built (and so its `stop`) a stop interrupts init or the build: without this SIGTERM
    # would kill the process (-15) and Ctrl-C end it with a traceback.
    _hold_stops()
    try:
        _init_rclpy(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except KeyboardInterrupt:
        _shutdown()
        return 0
    obj = spinner = None
    built = False
    try:
        obj = make_node()
        for sig in STOP_SIGNALS:
            signal.signal(sig, lambda *_: obj.stop.set())
        built = True
        spinner = threading.Thread(target=_spin_until, args=(obj.node, obj.stop), daemon=True)
        spinner.start()
        return work(obj)
    except KeyboardInterrupt:
        if built:
            raise
        for sig in STOP_SIGNALS:  # stopped while being built; a second stop waits for cleanup
            signal.signal(sig, signal.SIG_IGN)
        return 0
    except StopRequested:  # the work saw the stop while it waited for its peers, before anything was trained
        return 0
    except ValueError as exc:
        print(f'{name}: {exc}', file=sys.stderr)
        return 2
    except Exception as exc:  # a dead service or worker: one line for the launcher, then non-zero
        print(f'{name}: {type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ""}', file=sys.stderr)
        return 1
    finally:
        if obj is not None:
            obj.stop.set()
            # The spinner leaves its spin_once within 0.1 s; destroying the node (or exiting) while it is still
            # inside rclpy's C++ wait aborts the process ("terminate called without an active exception", seen
            # under load in the policy node's corrupt-resume test).
            if spinner is not None:
                spinner.join(timeout=5.0)
            obj.node.destroy_node()
        _shutdown()


def _spin_until(node, stop: threading.Event) -> None:
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    try:
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.1)
    except Exception:  # the context was shut down under us: nothing left to serve
        pass
    finally:
        try:
            executor.remove_node(node)
            executor.shutdown()
        except Exception:  # a context already shut down has nothing left to release here
            pass


def declare_config(node, cls, prefix: str = '', descriptions: dict = None, skip=(), defaults=None):
    """Declare every field of the dataclass `cls` as a ROS parameter `<prefix><field>` (described by
    `descriptions` or the field's docstring), read them back, and return `cls(**values)`. Numbers are typed
    dynamically and coerced to the field's type, so `rate: 1` works for a float; a wrong type is a ValueError
    naming the parameter (run_node turns it into a one-line exit). `defaults`: an instance of `cls` whose values
    the node declares instead of the class's own (a node whose default is 'take it from the task spec')."""
    import dataclasses
    from rcl_interfaces.msg import ParameterDescriptor
    from rclpy.parameter import Parameter
    docs = dict(field_docs(cls))
    docs.update(descriptions or getattr(cls, 'DESCRIPTIONS', {}) or {})
    defaults, values = (defaults if defaults is not None else cls()), {}
    for field in dataclasses.fields(cls):
        if field.name in skip:
            continue
        name, default = prefix + field.name, getattr(defaults, field.name)
        # read-only: a node reads its parameters once, at start; `ros2 param set` is refused, not silently ignored
        desc = ParameterDescriptor(description=docs.get(field.name, ''), dynamic_typing=True, read_only=True)
        if isinstance(default, list) and not default:  # no value to infer the type from: the annotation's
            item = getattr(field.type, '__args__', (str,))[0]
            kind = {int: Parameter.Type.INTEGER_ARRAY, float: Parameter.Type.DOUBLE_ARRAY}.get(
                item, Parameter.Type.STRING_ARRAY)
            desc.dynamic_typing = False  # rclpy refuses a declared type together with dynamic typing
            declared = node.declare_parameter(name, kind, desc).value
        else:
            declared = node.declare_parameter(name, default, desc).value
        values[field.name] = coerce(name, declared, default)
    return dataclasses.replace(defaults, **values)


def refuse_unknown_parameters(node, hints: dict = None) -> None:
    """After all declarations: a parameter given to this node (-p or a params file) that it does not declare is a
    mistake the user must hear of (rclpy would ignore it silently). ValueError naming them; `hints` maps a name
    to where it belongs instead."""
    declared = set(node._parameters)  # rclpy keeps no public list of the overrides it was given
    unknown = sorted(name for name in getattr(node, '_parameter_overrides', {}) if name not in declared)
    if unknown:
        hints = hints or {}
        said = '; '.join(f'{name}{" (" + hints[name] + ")" if name in hints else ""}' for name in unknown[:8])
        raise ValueError(f'{node.get_name()} has no parameter {said}')


def declare_checked(node, cls, prefix: str = '', **kwargs):
    """declare_config, then the config's validate(); its errors name the ROS parameter ('A3CConfig.t_max = 0'
    becomes 'parameter a3c.t_max = 0'), for the one-line exit 2."""
    try:
        return declare_config(node, cls, prefix=prefix, **kwargs).validate()
    except ValueError as exc:
        raise ValueError(str(exc).replace(f'{cls.__name__}.', f'parameter {prefix}')) from exc


def latched_qos():
    """Depth 1, reliable, transient local: a late subscriber gets the latest message (task spec, phase status)."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE)
