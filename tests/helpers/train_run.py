"""Helpers for the end-to-end tests of `trl train`: the processes of a run (found through /proc) and the
agreement of its files after a crash."""
import csv
import json
import os
import pathlib
import time

import torch

from helpers.ros_proc import REPO
from trl_learning.training_stats import read_metrics

CONFIG = REPO / 'tests' / 'data' / 'maze5_system.yaml'
TRL = str(REPO / 'ros2_ws/install/trl_tools/lib/trl_tools/trl')


def cmdline(pid) -> str:
    try:
        return pathlib.Path(f'/proc/{pid}/cmdline').read_bytes().replace(b'\0', b' ').decode(errors='replace')
    except OSError:
        return ''


def processes_mentioning(text: str):
    """(pid, command line) of every process whose command line contains `text` (the run folder is in every
    node's --params-file)."""
    found = []
    for proc in pathlib.Path('/proc').iterdir():
        if proc.name.isdigit() and int(proc.name) != os.getpid():
            line = cmdline(proc.name)
            if text in line:
                found.append((int(proc.name), line))
    return found


def no_orphans(run_dir, timeout=10.0):
    """The processes of the run that are still there after `timeout` s (an empty list: none)."""
    deadline = time.monotonic() + timeout
    while processes_mentioning(str(run_dir.resolve())) and time.monotonic() < deadline:
        time.sleep(0.2)
    return processes_mentioning(str(run_dir.resolve()))


def parents():
    """pid -> parent pid of every process."""
    out = {}
    for proc in pathlib.Path('/proc').iterdir():
        if proc.name.isdigit():
            try:
                out[int(proc.name)] = int((proc / 'stat').read_text().rsplit(')', 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
    return out


def descendants(pid):
    """Every process below `pid` (the nodes, the policy node's A3C workers and their resource tracker)."""
    tree, found = parents(), {pid}
    grew = True
    while grew:
        grew = False
        for child, parent in tree.items():
            if parent in found and child not in found:
                found.add(child)
                grew = True
    return found - {pid}


def alive(pid):
    """Not gone and not a zombie (a process that ended but nobody reaped yet has ended all the same)."""
    try:
        return pathlib.Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()[0] != 'Z'
    except (OSError, IndexError):
        return False


def node_pid(executable: str, run_dir: pathlib.Path):
    """The pid of a node of this run (its command line names the executable and the run folder; sim_node:
    worker 0's)."""
    for pid, line in processes_mentioning(str(run_dir.resolve())):
        if f'/{executable} ' in line and (executable != 'sim_node' or 'worker0' in line):
            return pid
    return None


def listing(folder):
    """Every file and folder below `folder` with its size and modification time."""
    return sorted((str(p.relative_to(folder)), p.stat().st_size, p.stat().st_mtime_ns)
                  for p in pathlib.Path(folder).rglob('*'))


def rows(path):
    with open(path, newline='') as f:
        return list(csv.DictReader(f))


def status(run_dir):
    try:
        return json.loads((run_dir / 'status.json').read_text())
    except (OSError, ValueError):
        return {}


def wait_for(predicate, timeout, what):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.2)
    raise AssertionError(f'timed out after {timeout} s waiting for {what}')


def consistent(run_dir):
    """The run's files agree after a crash: curriculum.json's phases_done P and tendency.pt's trained_phase T
    have T == P or T == P + 1 (the tendency's save comes first; a resumed curriculum that redoes phase T makes
    the tendency node roll back, and then T == P); policy.pt loads; metrics.csv's env_steps never run backwards.
    Returns (P, T, the curriculum's status, the env_steps column)."""
    resume = json.loads((run_dir / 'curriculum.json').read_text()) if (run_dir / 'curriculum.json').exists() \
        else {'phases_done': 0, 'status': 'training'}
    tendency = torch.load(run_dir / 'tendency.pt', weights_only=True) if (run_dir / 'tendency.pt').exists() \
        else {'trained_phase': 0}
    p, t = int(resume['phases_done']), int(tendency['trained_phase'])
    assert t in (p, p + 1), f'tendency trained through phase {t}, curriculum saved after phase {p}'
    if (run_dir / 'policy.pt').exists():
        torch.load(run_dir / 'policy.pt', weights_only=True)
    steps = [r['env_steps'] for r in read_metrics(run_dir / 'metrics.csv')]
    assert steps == sorted(steps), 'metrics.csv env_steps ran backwards'
    return p, t, resume['status'], steps
