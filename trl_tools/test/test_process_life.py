"""Processes end with the process that started them: PR_SET_PDEATHSIG (trl_learning.process_life), the launcher's
nodes and the policy node's A3C workers, including a worker stuck in a call that will not return."""
import multiprocessing
import os
import pathlib
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from trl_learning.process_life import watch_worker
from trl_sim.maze import Maze

linux_only = pytest.mark.skipif(not sys.platform.startswith('linux'), reason='PR_SET_PDEATHSIG is Linux only')


def _gone(pid: int) -> bool:
    """No such process, or a zombie (nobody reaped it yet: it has ended all the same)."""
    try:
        return pathlib.Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()[0] == 'Z'
    except (OSError, IndexError):
        return True


def _wait(predicate, timeout_s: float, step_s: float = 0.02) -> float:
    """Seconds until predicate() held; raises AssertionError after timeout_s."""
    start = time.monotonic()
    while not predicate():
        if time.monotonic() - start > timeout_s:
            raise AssertionError(f'not within {timeout_s} s')
        time.sleep(step_s)
    return time.monotonic() - start


def _children(pid: int) -> list:
    out = []
    for proc in pathlib.Path('/proc').iterdir():
        if proc.name.isdigit():
            try:
                if int((proc / 'stat').read_text().rsplit(')', 1)[1].split()[1]) == pid:
                    out.append(int(proc.name))
            except (OSError, IndexError, ValueError):
                continue
    return out


@linux_only
def test_a_child_that_asked_for_it_dies_with_its_parent():
    parent = subprocess.Popen([sys.executable, '-c', textwrap.dedent('''
        import functools, os, signal, subprocess, sys, time
        from trl_learning.process_life import die_with_parent
        child = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(60)'],
                                 preexec_fn=functools.partial(die_with_parent, signal.SIGKILL, os.getpid()))
        print(child.pid, flush=True)
        time.sleep(60)
    ''')], stdout=subprocess.PIPE, text=True)
    try:
        child = int(parent.stdout.readline())
        assert not _gone(child)
        parent.kill()
        parent.wait(10)
        took = _wait(lambda: _gone(child), 5.0)
        assert took < 1.0, took
    finally:
        parent.kill()
        try:
            os.kill(child, signal.SIGKILL)
        except (ProcessLookupError, UnboundLocalError):
            pass


@linux_only
def test_a_child_whose_parent_is_already_gone_gets_the_signal_at_once():
    done = subprocess.run([sys.executable, '-c', 'import signal\n'
                           'from trl_learning.process_life import die_with_parent\n'
                           'die_with_parent(signal.SIGKILL, -1)\nprint("still here")'],
                          capture_output=True, text=True, timeout=30)
    assert done.returncode == -signal.SIGKILL and 'still here' not in done.stdout


def _stuck_after_stop(stop, parent_pid, grace_s, watching=None):
    watch_worker(stop, parent_pid, grace_s=grace_s, what='test worker')
    if watching is not None:
        watching.set()
    time.sleep(60)  # a call that does not return


@linux_only
def test_a_worker_asked_to_stop_but_stuck_leaves_after_the_grace_time():
    ctx = multiprocessing.get_context('spawn')
    stop, watching = ctx.Event(), ctx.Event()
    proc = ctx.Process(target=_stuck_after_stop, args=(stop, os.getpid(), 0.5, watching), daemon=True)
    proc.start()
    try:
        # its watcher must be up before the stop: a spawn under load can take longer than any fixed sleep, and
        # a stop that comes before the watcher starts ends the worker at once (the test below)
        assert watching.wait(60)
        time.sleep(1.0)  # the watcher must not end a worker that was not asked to stop
        assert proc.is_alive()
        stop.set()
        start = time.monotonic()
        proc.join(10)
        took = time.monotonic() - start
        assert proc.exitcode == 0 and 0.4 < took < 2.5, (proc.exitcode, took)
    finally:
        if proc.is_alive():
            proc.kill()


@linux_only
def test_a_worker_that_starts_after_the_stop_leaves_at_once():
    """Stopped while it was still starting (spawning takes seconds): it has no work of its own to finish."""
    ctx = multiprocessing.get_context('spawn')
    stop = ctx.Event()
    stop.set()
    proc = ctx.Process(target=_stuck_after_stop, args=(stop, os.getpid(), 60.0), daemon=True)
    proc.start()
    try:
        proc.join(30)  # the start of a Python process, not the 60 s of grace
        assert proc.exitcode == 0
    finally:
        if proc.is_alive():
            proc.kill()


class HangingMaze(Maze):
    """A maze whose step never returns after `hang_after` steps: a sim node that died during a service call."""

    def __init__(self, hang_after: int, mark_dir=None):
        super().__init__(7, 10, 3)
        self.hang_after, self.steps_done, self.mark_dir = hang_after, 0, mark_dir

    def step(self, action):
        self.steps_done += 1
        if self.steps_done > self.hang_after:
            if self.mark_dir:
                (pathlib.Path(self.mark_dir) / str(os.getpid())).touch()  # "now hanging"
            time.sleep(3600)
        return super().step(action)


class HangingMazeFactory:
    def __init__(self, hang_after: int = 30, mark_dir=None):
        self.hang_after, self.mark_dir = hang_after, mark_dir

    def __call__(self, worker_id: int = 0):
        return HangingMaze(self.hang_after, self.mark_dir)


def test_a3c_train_returns_soon_after_the_stop_even_with_workers_stuck_in_their_env():
    """The policy node's stop (Ctrl-C, SIGTERM) while its sim nodes are gone: the workers' calls hang, and without
    the watcher A3C.train waits for them (the ROS calls time out after 30 s; here they never return)."""
    from trl_learning.a3c import A3C, A3CConfig
    a3c = A3C(A3CConfig(workers=2, seed=0), (5, 9, 9), 4)
    outcomes, stopped_at = [], []

    def should_stop():
        # both workers hang after 35 steps (episodes of 10): no outcome for 1 s after some came
        if not stopped_at and outcomes and time.monotonic() - outcomes[-1] > 1.0:
            stopped_at.append(time.monotonic())
        return bool(stopped_at)

    a3c.train(HangingMazeFactory(hang_after=35), 10_000, outcome_sink=lambda o: outcomes.append(time.monotonic()),
              should_stop=should_stop, timeout_s=30)  # broken: TimeoutError after 30 s
    took = time.monotonic() - stopped_at[0]
    assert len(outcomes) >= 2 and took < 3.5, (len(outcomes), took)  # 1 s of grace, then the exit


@linux_only
def test_a3c_workers_die_with_their_parent(tmp_path):
    """A policy node that is SIGKILLed (or dies any other way): its workers go at once, even mid-call."""
    here = pathlib.Path(__file__).parent
    parent = subprocess.Popen([sys.executable, '-c', textwrap.dedent(f'''
        import sys
        sys.path.insert(0, {str(here)!r})
        from test_process_life import HangingMazeFactory
        from trl_learning.a3c import A3C, A3CConfig
        if __name__ == '__main__':
            A3C(A3CConfig(workers=2, seed=0), (5, 9, 9), 4).train(
                HangingMazeFactory(hang_after=5, mark_dir={str(tmp_path)!r}), 10_000, timeout_s=120)
    ''')], stderr=open(tmp_path / 'stderr', 'w'))  # the killed parent's resource tracker warns of its semaphores
    workers = []
    try:
        def workers_hang():
            workers[:] = [int(p.name) for p in tmp_path.iterdir() if p.name.isdigit()]
            return len(workers) == 2
        _wait(workers_hang, 90.0, 0.1)  # both in a step that never returns
        assert sorted(workers) == sorted(pid for pid in _children(parent.pid)
                                         if b'spawn_main' in pathlib.Path(f'/proc/{pid}/cmdline').read_bytes())
        parent.kill()
        parent.wait(10)
        took = _wait(lambda: all(_gone(pid) for pid in workers), 5.0)
        assert took < 1.5, took
    finally:
        parent.kill()
        _kill_all(workers)


def _kill_all(pids):
    """Leave nothing behind, whatever the test got to."""
    for pid in pids:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


_STUBBORN_NODE = '''
import signal, subprocess, sys, time
signal.signal(signal.SIGTERM, signal.SIG_IGN)  # a node stuck in a call: the SIGTERM does not end it
child = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(60)'])  # in its group, as workers are
print(child.pid, flush=True)
time.sleep(60)
'''


@linux_only
def test_a_node_that_outlives_the_sigterm_is_killed_with_its_group_by_the_reaper(tmp_path):
    """The backstop for a node that does not end on the SIGTERM of a killed launcher: the reaper kills its whole
    process group (its children included) REAPER_GRACE_S later."""
    from trl_tools.supervisor import REAPER_GRACE_S
    launcher = subprocess.Popen([sys.executable, '-c', textwrap.dedent(f'''
        import dataclasses, pathlib, sys, time
        from trl_tools.supervisor import Supervisor

        @dataclasses.dataclass
        class Stubborn:
            name: str

            def command(self, params_file):
                return [sys.executable, '-c', {_STUBBORN_NODE!r}]

        running = Supervisor(pathlib.Path({str(tmp_path)!r}), pathlib.Path('nodes.yaml')).start(Stubborn('node'))
        print(running.proc.pid, flush=True)
        time.sleep(60)
    ''')], stdout=subprocess.PIPE, text=True)
    pids = []
    try:
        node = int(launcher.stdout.readline())
        log = tmp_path / 'logs' / 'node.log'
        _wait(lambda: log.exists() and log.read_text().strip().isdigit(), 30.0)
        pids = [node, int(log.read_text())]
        launcher.kill()
        launcher.wait(10)
        took = _wait(lambda: all(_gone(pid) for pid in pids), REAPER_GRACE_S + 5.0)
        assert took < REAPER_GRACE_S + 1.0, took
    finally:
        launcher.kill()
        _kill_all(pids)


def test_after_a_clean_stop_the_reaper_is_gone_and_kills_nothing(tmp_path):
    from trl_tools.supervisor import Supervisor

    class Sleeper:
        name = 'sleeper'

        def command(self, params_file):
            return [sys.executable, '-c', 'import time; time.sleep(60)']
    sup = Supervisor(tmp_path, tmp_path / 'nodes.yaml')  # not a run's params.yaml: taken as it is
    running = sup.start(Sleeper())
    reaper = sup._reaper
    assert reaper is not None and reaper.poll() is None
    sup.stop_all()
    assert running.proc.returncode is not None and sup._reaper is None and reaper.returncode == 0
