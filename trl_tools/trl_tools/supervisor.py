"""Starting and stopping the node processes of a run, the way ros2 launch does.

Each node runs in a session (process group) of its own with its output in <run>/logs/<name>.log. Stopping
sends SIGINT (what Ctrl-C sends; every trl-ros node shuts down cleanly on it), waits, then kills the whole
group, so the policy node's worker processes go with it: no process outlives the launcher. Should the launcher
itself be killed (SIGKILL, a crash), Linux sends every node SIGTERM (PR_SET_PDEATHSIG,
trl_learning.process_life), which they also handle cleanly: the policy node stops its A3C workers (a worker
stuck in a call to a sim node that is already gone leaves 1 s after the stop) and saves its checkpoint, and a
worker whose policy node is gone gets SIGKILL from the kernel the same way; that takes about 2 s. A node that is
still there REAPER_GRACE_S after the launcher died (stuck in a call of its own to a node that is gone: the
calls time out after 30 s) is killed with its whole process group by the reaper, a small process the launcher
starts next to its nodes: it reads the nodes' process groups from a pipe, and the pipe's end (EOF without a
"done") is how it learns that the launcher died. So every process of a run is gone within about 3.5 s.
"""
import dataclasses
import functools
import os
import pathlib
import signal
import subprocess
import sys
import time
from typing import Dict, List, Optional

from trl_learning.checkpoint import no_space_error
from trl_learning.process_life import die_with_parent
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


def exit_reason(returncode: int) -> str:
    """'exited with code 1', or 'killed by SIGKILL' for a process ended by a signal (a negative returncode)."""
    if returncode is not None and returncode < 0:
        try:
            return f'killed by {signal.Signals(-returncode).name}'
        except ValueError:
            return f'killed by signal {-returncode}'
    return f'exited with code {returncode}'


REAPER_GRACE_S = 3.0
_REAPER = r'''
import os, signal, sys, time
groups = set()
for line in sys.stdin:  # "+<pgid>" a node started, "-<pgid>" it was stopped, "done" the launcher ended cleanly
    line = line.strip()
    if line == 'done':
        sys.exit(0)
    if line[:1] in '+-' and line[1:].isdigit():
        (groups.add if line[0] == '+' else groups.discard)(int(line[1:]))
# EOF without "done": the launcher died. Its nodes got SIGTERM (PR_SET_PDEATHSIG); a group still there after the
# grace time gets SIGKILL, every process of it (the policy node's A3C workers too).


def live(groups):
    """The groups with a process that is not a zombie (an init that does not reap leaves those)."""
    if not os.path.isdir('/proc/self'):
        out = set()
        for group in groups:
            try:
                os.killpg(group, 0)
                out.add(group)
            except ProcessLookupError:
                pass
        return out
    out = set()
    for name in os.listdir('/proc'):
        if name.isdigit():
            try:
                with open(f'/proc/{name}/stat') as f:
                    fields = f.read().rsplit(')', 1)[1].split()
            except (OSError, IndexError):
                continue
            if fields[0] != 'Z' and int(fields[2]) in groups:
                out.add(int(fields[2]))
    return out


deadline = time.monotonic() + float(sys.argv[1])
while groups and time.monotonic() < deadline:
    groups = live(groups)
    time.sleep(0.1)
for group in live(groups):
    try:
        os.killpg(group, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
'''


def _die_with_parent(launcher_pid: int) -> None:
    """In the child before exec: SIGTERM when the launcher dies (Linux prctl; elsewhere a no-op), at once when it
    died before this line. And SIGINT back to its default: a launcher started from a script's background job
    inherits SIGINT ignored, and a node that inherited that would never hear the launcher's stop."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    die_with_parent(signal.SIGTERM, launcher_pid)


class Supervisor:
    def __init__(self, run_dir: pathlib.Path, params_file: pathlib.Path, env: Optional[Dict[str, str]] = None):
        """`params_file`: what every node gets as --params-file. The run's own params.yaml (its run-folder paths are
        relative to the folder) is turned into the session's params.session.yaml first (absolute paths), so the
        nodes never resolve a run path against their working directory."""
        self.logs = run_dir / 'logs'
        try:
            self.logs.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise no_space_error(exc, self.logs) or exc
        if pathlib.Path(params_file).resolve() == (pathlib.Path(run_dir) / 'params.yaml').resolve():
            from trl_tools import launch_plan
            params_file = launch_plan.write_session_params(launch_plan.read_run_config(run_dir), run_dir)
        self.params_file = params_file
        self.env = dict(env or os.environ)
        self.env.setdefault('PYTHONUNBUFFERED', '1')
        self.running: List[Running] = []
        self._reaper: Optional[subprocess.Popen] = None

    def _tell_reaper(self, line: str) -> None:
        """Started with the first node (a session of its own: Ctrl-C in the terminal does not reach it)."""
        if self._reaper is None or self._reaper.poll() is not None:
            if line.startswith('-') or line == 'done':
                return
            self._reaper = subprocess.Popen([sys.executable, '-I', '-c', _REAPER, str(REAPER_GRACE_S)],
                                            stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                            stderr=subprocess.DEVNULL, start_new_session=True, text=True)
        try:
            self._reaper.stdin.write(line + '\n')
            self._reaper.stdin.flush()
            if line == 'done':
                self._reaper.stdin.close()
                self._reaper.wait(5)
                self._reaper = None
        except (OSError, ValueError, subprocess.TimeoutExpired):  # it is gone: nothing to tell
            self._reaper = None

    def start(self, spec: NodeLaunch, log_name: Optional[str] = None) -> Running:
        log = self.logs / f'{log_name or spec.name}.log'
        try:
            out = open(log, 'a')
        except OSError as exc:
            raise no_space_error(exc, log) or exc
        try:
            proc = subprocess.Popen(spec.command(self.params_file), stdout=out, stderr=subprocess.STDOUT,
                                    env=self.env, start_new_session=True,
                                    preexec_fn=functools.partial(_die_with_parent, os.getpid()))
        finally:
            out.close()  # the child holds its own copy
        running = Running(spec, proc, log)
        self.running.append(running)
        self._tell_reaper(f'+{proc.pid}')  # start_new_session: the node's pid is its process group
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
            self._tell_reaper(f'-{proc.pid}')
        return rc

    def stop_all(self) -> Dict[str, int]:
        """Reverse start order: the policy first (it saves its checkpoint), the drivers last. Then the reaper
        ends too (a later start() starts a new one)."""
        codes = {}
        for r in list(reversed(self.running)):
            codes[r.spec.name] = self.stop(r)
        self._tell_reaper('done')
        return codes

    def wait(self, running: Running, timeout_s: float) -> Optional[int]:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if running.proc.poll() is not None:
                return running.proc.returncode
            time.sleep(0.1)
        return None
