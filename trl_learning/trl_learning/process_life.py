"""Processes that end with the process that started them: the launcher's nodes, the policy node's A3C workers.

`die_with_parent(sig)` asks Linux for `sig` when the parent goes (prctl(PR_SET_PDEATHSIG)); elsewhere it is a
no-op that returns False. The kernel sends the signal when the parent *thread* that started the child exits, not
the whole parent process, so start such children from a thread that lives as long as they should: the launcher
starts its nodes from its main thread, and A3C.train (which starts the workers) blocks until its workers are gone,
whatever thread calls it (the policy node calls it from its main thread).

`watch_worker(stop, parent_pid)` is the rest of a worker's end: it notices a parent that died before the prctl
(or where there is no prctl) and a worker that, asked to stop, is still stuck after a grace time, typically in a
service call to a node that is already gone (its timeout is 30 s), while its parent waits for it to stop.
"""
import os
import signal
import sys
import threading
import time

PR_SET_PDEATHSIG = 1


def _load_libc():
    if not sys.platform.startswith('linux'):
        return None
    try:
        import ctypes
        return ctypes.CDLL(None, use_errno=True)
    except OSError:
        return None


# loaded at import, not in die_with_parent: that may run between fork and exec (subprocess's preexec_fn), where
# loading a library is not safe
_LIBC = _load_libc()


def die_with_parent(sig: int = signal.SIGTERM, parent_pid: int = None) -> bool:
    """Have the kernel send `sig` to this process when its parent exits. With `parent_pid` (the parent's pid as
    the parent knew it): a parent that is already gone (it died before we got here) gets us `sig` at once.
    True where the kernel took the request (Linux)."""
    ok = False
    if _LIBC is not None:
        try:
            ok = _LIBC.prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0) == 0
        except (AttributeError, OSError):
            ok = False
    if parent_pid is not None and os.getppid() != parent_pid:
        os.kill(os.getpid(), sig)
    return ok


def _main_thread_busy(avoid_files) -> bool:
    """True while the main thread runs multiprocessing code (it may hold a lock that other processes take: an
    Event, a Value) or code of `avoid_files` (e.g. a worker's own loop, which holds the counter lock)."""
    frame = sys._current_frames().get(threading.main_thread().ident)
    if frame is None:
        return False
    name = frame.f_code.co_filename
    return (os.sep + 'multiprocessing' + os.sep) in name or name in avoid_files


def watch_worker(stop, parent_pid: int, grace_s: float = 1.0, poll_s: float = 0.1, avoid_files=(),
                 what: str = 'worker') -> threading.Thread:
    """A daemon thread that ends this process with os._exit (no cleanup, no traceback) when
    - the parent is gone (os.getppid() is no longer `parent_pid`), at once, or
    - `stop` (a multiprocessing Event) has been set for `grace_s` seconds and we are still here: one line to
      stderr, then exit 0, as if the work had stopped as asked; a stop that came before this call (the worker
      was still starting) ends it at once, as there is no work of its own to finish.
    Before exiting it waits (at most 1 s) until the main thread is out of multiprocessing code and out of
    `avoid_files`, so that no lock which the parent also takes is left held by a dead process."""
    early = stop.is_set()

    def run():
        stopped_at = time.monotonic() - grace_s if early else None
        while True:
            if os.getppid() != parent_pid:
                os._exit(1)
            if stopped_at is None and stop.is_set():
                stopped_at = time.monotonic()
            if stopped_at is not None and time.monotonic() - stopped_at >= grace_s:
                break
            time.sleep(poll_s)
        deadline = time.monotonic() + 1.0
        while _main_thread_busy(set(avoid_files)) and time.monotonic() < deadline:
            time.sleep(0.01)
        if not early:
            try:
                print(f'{what} (pid {os.getpid()}): still busy {grace_s:g} s after the stop (a service call that '
                      f'does not return?); exiting without finishing it', file=sys.stderr, flush=True)
            except OSError:
                pass
        os._exit(0)
    thread = threading.Thread(target=run, name=f'{what}-watch', daemon=True)
    thread.start()
    return thread
