"""The whole node suite, as `trl train` starts it: separate processes on a 5 x 5 maze.

Checks that phases advance, hints arrive, outcomes are counted, the bag is written and reads back with rosbags,
the run folder holds what the README says, `trl eval` works, Ctrl-C leaves no orphan process and `--resume`
continues the run (in a copy of the run folder, leaving the original alone), a node that dies stops the launcher
with a one-line reason, and a SIGKILLed launcher takes every node and A3C worker with it within 5 s.
"""
import csv
import json
import os
import pathlib
import shutil
import signal
import subprocess
import time

import cv2
import pytest
import yaml

from helpers.ros_proc import REPO
from trl_tools.bags import bag_info

pytestmark = pytest.mark.ros
CONFIG = REPO / 'tests' / 'data' / 'maze5_system.yaml'
TRL = str(REPO / 'ros2_ws/install/trl_tools/lib/trl_tools/trl')


def _processes_mentioning(text: str):
    """pids whose command line contains `text` (the run folder is in every node's --params-file)."""
    found = []
    for proc in pathlib.Path('/proc').iterdir():
        if proc.name.isdigit():
            try:
                cmdline = (proc / 'cmdline').read_bytes().replace(b'\0', b' ').decode(errors='replace')
            except OSError:
                continue
            if text in cmdline and int(proc.name) != os.getpid():
                found.append((int(proc.name), cmdline))
    return found


def _no_orphans(run_dir, timeout=10.0):
    deadline = time.monotonic() + timeout
    while _processes_mentioning(str(run_dir.resolve())) and time.monotonic() < deadline:
        time.sleep(0.2)
    return _processes_mentioning(str(run_dir.resolve()))


def _parents():
    """pid -> parent pid of every process."""
    out = {}
    for proc in pathlib.Path('/proc').iterdir():
        if proc.name.isdigit():
            try:
                out[int(proc.name)] = int((proc / 'stat').read_text().rsplit(')', 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
    return out


def _descendants(pid):
    """Every process below `pid` (the nodes, the policy node's A3C workers and their resource tracker)."""
    parents, found = _parents(), {pid}
    grew = True
    while grew:
        grew = False
        for child, parent in parents.items():
            if parent in found and child not in found:
                found.add(child)
                grew = True
    return found - {pid}


def _alive(pid):
    """Not gone and not a zombie (a process that ended but nobody reaped yet has ended all the same)."""
    try:
        return pathlib.Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()[0] != 'Z'
    except (OSError, IndexError):
        return False


def _cmdline(pid):
    try:
        return pathlib.Path(f'/proc/{pid}/cmdline').read_bytes().replace(b'\0', b' ').decode(errors='replace')
    except OSError:
        return ''


def _listing(folder):
    """Every file and folder below `folder` with its size and modification time."""
    return sorted((str(p.relative_to(folder)), p.stat().st_size, p.stat().st_mtime_ns)
                  for p in pathlib.Path(folder).rglob('*'))


def _rows(path):
    with open(path, newline='') as f:
        return list(csv.DictReader(f))


def _only_run(root):
    runs = list(pathlib.Path(root).iterdir())
    assert len(runs) == 1, runs
    return runs[0]


def _start_train(tmp_path, *extra):
    return subprocess.Popen([TRL, 'train', str(CONFIG), '--runs', str(tmp_path), *extra], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)


@pytest.mark.timeout(1200)  # an end-to-end run: minutes under load
def test_train_ctrl_c_resume_to_the_task_start_with_bags_and_nothing_left_behind(tmp_path):
    """One run, as a user would have it: start with --record, Ctrl-C after two phases, --resume to the end."""
    proc = _start_train(tmp_path, '--record')
    try:
        deadline = time.monotonic() + 240
        run = None
        while time.monotonic() < deadline:
            runs = list(tmp_path.iterdir())
            run = runs[0] if runs else None
            if run and (run / 'phases.csv').exists() and len(_rows(run / 'phases.csv')) >= 2:
                break
            time.sleep(0.5)
        assert run is not None and len(_rows(run / 'phases.csv')) >= 2
        os.kill(proc.pid, signal.SIGINT)  # what Ctrl-C in the launcher's terminal delivers
        output, _ = proc.communicate(timeout=90)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, output[-2000:]
    assert f'trl train --resume {run}' in output
    assert 'phase 1 ' in output and 'env steps' in output and 'hint rate' in output  # live progress
    assert not _no_orphans(run)
    before = _rows(run / 'phases.csv')
    rows_before = _rows(run / 'metrics.csv')
    steps_before = max(int(r['env_steps']) for r in rows_before)
    assert (run / 'policy.pt').is_file() and (run / 'curriculum.json').is_file()
    info = bag_info(run / 'bag')  # the interrupted part's bag was finalised
    assert {t.name for t in info.topics} >= {'/trl/curriculum_node/phase_status', '/trl/policy_node/stats'}

    # the run folder is relocatable: resume a copy somewhere else; the original must not see a single write
    original, run = run, tmp_path / 'elsewhere' / f'copy of {run.name}'
    shutil.copytree(original, run)
    untouched = _listing(original)
    resumed = subprocess.run([TRL, 'train', '--resume', str(run), '--record'], capture_output=True, text=True,
                             timeout=480)
    assert resumed.returncode == 0, resumed.stdout[-3000:] + resumed.stderr[-2000:]
    assert '(resumed)' in resumed.stdout and 'curriculum done' in resumed.stdout
    assert 'from the task start succeed' in resumed.stdout
    assert not _no_orphans(run)
    assert _listing(original) == untouched
    assert f'resumed from {run.resolve()}/policy.pt' in (run / 'logs' / 'policy_node.log').read_text()
    session = (run / 'params.session.yaml').read_text()  # what the nodes got: the copy's paths, not the original's
    assert yaml.safe_load(session)['/**/policy_node']['ros__parameters']['run_dir'] == str(run.resolve())
    assert str(original) not in session

    phases = _rows(run / 'phases.csv')
    after = phases[len(before):]
    assert after, 'the resumed run trained no phase'  # maze5 needs more than the two phases before the Ctrl-C
    # the curriculum continued after its last saved phase, not from phase 1
    assert int(after[0]['phase_index']) == int(before[-1]['phase_index']) + 1 and after[0]['source'] != 'goal'
    assert phases[0]['source'] == 'goal' and len(phases) >= 2                # phases advanced
    assert [int(p['phase_index']) for p in phases] == list(range(1, len(phases) + 1))
    assert all(int(p['iterations']) >= 1 for p in phases)                    # outcomes were counted
    assert json.loads((run / 'curriculum.json').read_text())['status'] == 'done'
    status = json.loads((run / 'status.json').read_text())
    assert status['state'] == 'done' and status['episodes_reported'] > 0
    assert status['refused_outcomes'] == 0  # 'done' itself needs the final window mastered (train_final)
    metrics = _rows(run / 'metrics.csv')
    resumed_rows = metrics[len(rows_before):]
    assert resumed_rows and min(int(r['env_steps']) for r in resumed_rows) >= steps_before  # the count goes on
    steps = [int(r['env_steps']) for r in metrics]
    assert steps == sorted(steps)                                             # and never runs backwards
    # hints: none in phase 1 (Alg. 1: the classifier has seen nothing), and from phase 2 on they shape the reward.
    # Phase-1 episodes still running when the classifier's first update came in (phases.csv's row of phase 1 is
    # written right after it) get hints from then on, as phase 2's do: only those that ended before it began count
    # (the update itself takes ~1 s here; phase 1's last episodes end ~1 s before that row).
    first_update = float(phases[0]['wall_time'])
    phase1 = [r for r in metrics if int(r['phase_index']) == 1 and float(r['wall_time']) < first_update - 0.5]
    later = [r for r in metrics if int(r['phase_index']) >= 2]
    assert phase1 and all(float(r['tendency_return']) == 0 for r in phase1)
    assert sum(int(r['hinted_steps']) for r in later) > 0
    assert sum(float(r['tendency_return']) != 0 for r in later) > 0.5 * len(later), 'hints were mostly 0'
    assert max(int(r['phase_index']) for r in metrics) == len(phases) + 1     # + the final task-start stage
    ev = json.loads((run / 'eval.json').read_text())
    # sampled actions from the task start after the final window reached the 80 % mastery threshold: a policy
    # that learned nothing succeeds in ~0 of these (maze5: 12 steps to the exit, 60 allowed)
    assert ev['episodes'] == 10 and ev['success_rate'] >= 0.5, ev
    for png in ('learning_curve.png', 'phase_scatter.png'):
        img = cv2.imread(str(run / png))
        assert img is not None and img.shape == (500, 800, 3) and img.min() < 100  # drawn, not blank
    for name in ('params.yaml', 'launcher.yaml', 'goal.yaml', 'policy.pt', 'tendency.pt', 'phase_states.csv',
                 'summary.json', 'logs/policy_node.log', 'logs/curriculum_node.log'):
        assert (run / name).is_file(), name

    info = bag_info(run / 'bag-2')  # the resumed part recorded a second bag next to the first
    counts = {t.name: t.count for t in info.topics}
    assert counts.get('/trl/curriculum_node/phase_status', 0) >= 2, counts
    assert counts.get('/trl/policy_node/stats', 0) >= 5 and counts.get('/trl/worker0/sim_node/image_raw', 0) > 100
    from rosbags.rosbag2 import Reader
    from trl_tools.bags import trl_typestore
    store = trl_typestore()
    with Reader(run / 'bag-2') as reader:
        conns = [c for c in reader.connections if c.topic == '/trl/curriculum_node/phase_status']
        states = [store.deserialize_cdr(raw, c.msgtype).state for c, _, raw in reader.messages(connections=conns)]
    assert 'training' in states and states[-1] in ('final', 'done')

    again = subprocess.run([TRL, 'eval', str(run), '--episodes', '5'], capture_output=True, text=True,
                           timeout=180)
    assert again.returncode == 0 and 'success rate' in again.stdout and '/5 episodes' in again.stdout, \
        again.stdout + again.stderr
    assert not _no_orphans(run)


def test_a_node_that_dies_stops_the_launcher_with_its_reason(tmp_path):
    proc = _start_train(tmp_path)
    try:
        deadline = time.monotonic() + 120
        victim = []
        while time.monotonic() < deadline and not victim:
            runs = list(tmp_path.iterdir())
            if runs and (runs[0] / 'status.json').exists():
                victim = [pid for pid, cmd in _processes_mentioning(str(runs[0].resolve()))
                          if 'tendency_node --ros-args' in cmd]
            time.sleep(0.3)
        assert victim, 'the tendency node never started'
        os.kill(victim[0], signal.SIGKILL)
        output, _ = proc.communicate(timeout=90)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 1
    assert 'trl train: tendency_node killed by SIGKILL (log: ' in output, output[-2000:]
    assert not _no_orphans(_only_run(tmp_path))


def test_a_killed_launcher_takes_its_nodes_and_workers_with_it_within_5_s(tmp_path):
    proc = _start_train(tmp_path)
    try:
        def workers_at_work():
            """The policy node's two A3C workers (found through /proc: their command lines do not name the run),
            and episodes in metrics.csv: they are past their start, stepping their sim nodes."""
            below = _descendants(proc.pid)
            policy = [pid for pid in below if 'policy_node --ros-args' in _cmdline(pid)]
            parents = _parents()
            workers[:] = [pid for pid in below if 'spawn_main' in _cmdline(pid) and parents.get(pid) in policy]
            runs = list(tmp_path.iterdir())
            metrics = runs[0] / 'metrics.csv' if runs else None
            return len(workers) == 2 and metrics is not None and metrics.exists() and metrics.stat().st_size > 200
        workers = []
        deadline = time.monotonic() + 120
        while not workers_at_work() and time.monotonic() < deadline:
            time.sleep(0.3)
        assert len(workers) == 2 and workers_at_work(), 'the A3C workers never got to work'
        run = _only_run(tmp_path)
        everything = _descendants(proc.pid)
        assert len([pid for pid in everything if '--ros-args' in _cmdline(pid)]) == 6  # the nodes are up
        assert set(workers) <= everything
        os.kill(proc.pid, signal.SIGKILL)  # no chance to clean up: the kernel tells the nodes (PDEATHSIG)
        killed = time.monotonic()
        names = {pid: _cmdline(pid).split('/lib/')[-1][:120] for pid in everything}
        proc.communicate(timeout=30)
        ended = {}  # pid -> seconds after the kill
        while len(ended) < len(everything) and time.monotonic() - killed < 30:
            ended.update({pid: round(time.monotonic() - killed, 2) for pid in everything
                          if pid not in ended and not _alive(pid)})
            time.sleep(0.05)
        took = max(ended.values(), default=0.0)
        left = {pid: names[pid] for pid in everything if pid not in ended}
        slow = sorted((t, names[pid]) for pid, t in ended.items() if t >= 5.0)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        for pid in everything if 'everything' in locals() else ():  # a failed run: leave nothing behind
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)
    print(f'all {len(everything)} processes of the launcher gone {took:.1f} s after its SIGKILL')
    assert not left and took < 5.0, (took, left, slow)
    assert not _no_orphans(run, timeout=1)
