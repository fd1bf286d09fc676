"""Starting and stopping the node processes of a run, the way ros2 launch does.

Each node runs in a session (process group) of its own with its output in <run>/logs/<name>.log. Stopping
sends SIGINT (what Ctrl-C sends; every trl-ros node shuts down cleanly on it), waits, then kills the whole
group, so the policy node's worker processes go with it: no process outlives the launcher. Should the launcher
itself be killed (SIGKILL, a crash), Linux sends every node SIGTERM (PR_SET_PDEATHSIG), which they also handle
cleanly; the policy node's workers notice that their parent is gone and stop.
"""
import dataclasses
import os
import pathlib
import signal
import subprocess
import time
from typing import Dict, List, Optional

from trl_tools.launch_plan import NodeLaunch


@dataclasses.dataclass
class Running:
    spec: NodeLaunch
    proc: subprocess.Popen
    log: pathlib.Path


def last_line(path: pathlib.Path) -> str:
    """The last non-empty line of a log (the one-line reason a node gives when it exits)."""
    try:
        lines = [line.strip() for line in path.read_text(errors='replace').splitlines() if line.strip()]
    except OSError:
        return ''
    return lines[-1] if lines else ''


def _die_with_parent() -> None:
    """In the child before exec: SIGTERM when the launcher dies (Linux prctl; elsewhere a no-op)."""
    try:
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGTERM, 0, 0, 0)  # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):
        pass


class Supervisor:
    def __init__(self, run_dir: pathlib.Path, params_file: pathlib.Path, env: Optional[Dict[str, str]] = None):
        self.logs = run_dir / 'logs'
        self.logs.mkdir(parents=True, exist_ok=True)
        self.params_file = params_file
        self.env = dict(env or os.environ)
        self.env.setdefault('PYTHONUNBUFFERED', '1')
        self.running: List[Running] = []

    def start(self, spec: NodeLaunch, log_name: Optional[str] = None) -> Running:
        log = self.logs / f'{log_name or spec.name}.log'
        out = open(log, 'a')
        try:
            proc = subprocess.Popen(spec.command(self.params_file), stdout=out, stderr=subprocess.STDOUT,
                                    env=self.env, start_new_session=True, preexec_fn=_die_with_parent)
        finally:
            out.close()  # the child holds its own copy
        running = Running(spec, proc, log)
        self.running.append(running)
        return running

    def dead(self) -> Optional[Running]:
        """The first node that exited on its own, if any."""
        for r in self.running:
            if r.proc.poll() is not None:
                return r
        return None

    def stop(self, running: Running, timeout_s: float = 20.0) -> int:
        proc = running.proc
        if proc.poll() is None:
            try:
                os.killpg(proc.pid, signal.SIGINT)
            except ProcessLookupError:
                pass
            try:
                proc.wait(timeout_s)
            except subprocess.TimeoutExpired:
                pass
        # the group too: a node's children (A3C workers) must not outlive it
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        rc = proc.wait(5)
        if running in self.running:
            self.running.remove(running)
        return rc

    def stop_all(self) -> Dict[str, int]:
        """Reverse start order: the policy first (it saves its checkpoint), the drivers last."""
        codes = {}
        for r in list(reversed(self.running)):
            codes[r.spec.name] = self.stop(r)
        return codes

    def wait(self, running: Running, timeout_s: float) -> Optional[int]:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if running.proc.poll() is not None:
                return running.proc.returncode
            time.sleep(0.1)
        return None
