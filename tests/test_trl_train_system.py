"""The whole node suite, as `trl train` starts it: separate processes on a 5 x 5 maze.

One run, as a user would have it (one test, because each start of the suite costs ~10 s here): started with
--record, Ctrl-C after two phases, resumed in a copy of the run folder (the original untouched), each node
SIGKILLed once mid-phase and the run resumed after each kill, then resumed to the task start. Checked on the way:
phases advance, hints arrive, outcomes are counted, the bags are written and read back with rosbags, the run
folder holds what the README says, `trl eval` works, Ctrl-C leaves no orphan process, a node that dies stops the
launcher with a one-line reason, and after every kill the run's files agree (issue: crash-consistent checkpoints,
see helpers.train_run.consistent); policy.pt was saved on the way out whenever another node was the one killed.
And a SIGKILLed launcher takes every node and A3C worker with it within 5 s.
"""
import json
import os
import shutil
import signal
import subprocess
import time

import cv2
import pytest
import yaml

from helpers.train_run import (CONFIG, TRL, alive, cmdline, consistent, descendants, listing, no_orphans,
                               node_pid, parents, rows, status, wait_for)
from trl_tools.bags import bag_info

pytestmark = pytest.mark.ros
# executable -> the launcher's name for it (sim_node: worker 0's)
VICTIMS = {'tendency_node': 'tendency_node', 'curriculum_node': 'curriculum_node', 'policy_node': 'policy_node',
           'sim_node': 'sim_worker0'}


def _only_run(root):
    runs = list(root.iterdir())
    assert len(runs) == 1, runs
    return runs[0]


def _start_train(tmp_path, *extra, sigint_ignored=False):
    """`sigint_ignored`: start it as a script's background job would (SIGINT ignored on entry): Ctrl-C / kill -INT
    must stop it all the same (trl resets it, and so does the supervisor for the nodes)."""
    return subprocess.Popen([TRL, 'train', str(CONFIG), '--runs', str(tmp_path), *extra], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True,
                            preexec_fn=(lambda: signal.signal(signal.SIGINT, signal.SIG_IGN)) if sigint_ignored
                            else None)


def _episode_reported_since(run, t):
    """metrics.csv (a row per episode, flushed row by row) has a row written after wall time `t`."""
    try:
        last = rows(run / 'metrics.csv')[-1:]
    except OSError:
        return False
    return bool(last) and float(last[0]['wall_time']) > t


def _kill_each_node_once(run, tmp_path):
    """Resume `run`, SIGKILL one node while a phase after the resumed one trains, check the files; per node."""
    before = consistent(run)
    for round_, (victim, label) in enumerate(VICTIMS.items()):
        segment_start = time.time()
        with open(tmp_path / f'launcher-kill{round_}.log', 'w+') as log:
            proc = subprocess.Popen([TRL, 'train', '--resume', str(run)], stdout=log, stderr=subprocess.STDOUT,
                                    start_new_session=True, env=dict(os.environ, PYTHONUNBUFFERED='1'))
            try:
                done_before = before[0]
                # mid-phase: training a phase after the one it resumed from (a status written by this segment:
                # the file of the killed one says 'training' too), and the policy training in this segment (an
                # episode reported): the curriculum says 'training' as it resumes, and a policy node killed or
                # stopped before it has loaded anything has nothing to save (seen here: a kill 4 s after the
                # resume, the policy node still starting)
                wait_for(lambda: status(run).get('state') == 'training'
                         and status(run).get('wall_time', 0) > segment_start
                         and status(run).get('phase_index', 0) > max(done_before, 1)
                         and _episode_reported_since(run, segment_start), 240,
                         f'a phase to train before killing {victim}')
                pid = wait_for(lambda: node_pid(victim, run), 30, f'the {victim} process')
                os.kill(pid, signal.SIGKILL)
                killed_at = time.time()
                rc = proc.wait(timeout=90)
            finally:
                if proc.poll() is None:
                    os.killpg(proc.pid, signal.SIGKILL)
            log.seek(0)
            out = log.read()
        assert rc == 1, out[-2000:]
        # a node that dies stops the launcher with a one-line reason
        assert any(line.startswith(f'trl train: {label} killed by SIGKILL (log: ') for line in out.splitlines()), \
            out[-2000:]
        assert not no_orphans(run)
        p, t, state, steps = consistent(run)
        assert steps[:len(before[3])] == before[3]  # the same file, grown
        if victim != 'policy_node':  # the policy saved on its way out, with a peer dead and its calls hanging
            assert (run / 'policy.pt').stat().st_mtime >= killed_at, f'no policy.pt saved after {victim}'
        before = (p, t, state, steps)
    return before


@pytest.mark.timeout(1800)  # an end-to-end run: minutes under load
@pytest.mark.slow
def test_one_run_ctrl_c_each_node_sigkilled_then_resumed_to_the_task_start(tmp_path):
    proc = _start_train(tmp_path, '--record', sigint_ignored=True)
    try:
        deadline = time.monotonic() + 240
        run = None
        while time.monotonic() < deadline:
            runs = list(tmp_path.iterdir())
            run = runs[0] if runs else None
            if run and (run / 'phases.csv').exists() and len(rows(run / 'phases.csv')) >= 2:
                break
            time.sleep(0.5)
        assert run is not None and len(rows(run / 'phases.csv')) >= 2
        os.kill(proc.pid, signal.SIGINT)  # what Ctrl-C in the launcher's terminal delivers
        output, _ = proc.communicate(timeout=90)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, output[-2000:]
    assert f'trl train --resume {run}' in output
    assert 'phase 1 ' in output and 'env steps' in output and 'hint rate' in output  # live progress
    assert not no_orphans(run)
    before = rows(run / 'phases.csv')
    rows_before = rows(run / 'metrics.csv')
    steps_before = max(int(r['env_steps']) for r in rows_before)
    assert (run / 'policy.pt').is_file() and (run / 'curriculum.json').is_file()
    info = bag_info(run / 'bag')  # the interrupted part's bag was finalised
    assert {t.name for t in info.topics} >= {'/trl/curriculum_node/phase_status', '/trl/policy_node/stats'}

    # the run folder is relocatable: resume a copy somewhere else; the original must not see a single write
    original, run = run, tmp_path / 'elsewhere' / f'copy of {run.name}'
    shutil.copytree(original, run)
    untouched = listing(original)
    killed = _kill_each_node_once(run, tmp_path)
    resumed = subprocess.run([TRL, 'train', '--resume', str(run), '--record'], capture_output=True, text=True,
                             timeout=480)
    # the final evaluation (10 episodes) judges the run: after a final window of 10 at >= 80 % it can still
    # come out below 80 %; then exit 1 with the NOT MASTERED line, never a silent 0
    verdict = json.loads((run / 'summary.json').read_text())
    assert resumed.returncode == (0 if verdict['mastered'] else 1), resumed.stdout[-3000:] + resumed.stderr[-2000:]
    assert verdict['mastered'] == (verdict['eval_success_rate'] >= 0.8)
    assert ('NOT MASTERED' in resumed.stdout) != verdict['mastered']
    assert '(resumed)' in resumed.stdout and 'the curriculum is done' in resumed.stdout
    assert 'from the task start succeed' in resumed.stdout
    assert not no_orphans(run)
    assert listing(original) == untouched
    assert f'resumed from {run.resolve()}/policy.pt' in (run / 'logs' / 'policy_node.log').read_text()
    session = (run / 'params.session.yaml').read_text()  # what the nodes got: the copy's paths, not the original's
    assert yaml.safe_load(session)['/**/policy_node']['ros__parameters']['run_dir'] == str(run.resolve())
    assert str(original) not in session

    phases = rows(run / 'phases.csv')
    after = phases[len(before):]
    assert after, 'the resumed run trained no phase'  # maze5 needs more than the two phases before the Ctrl-C
    # the curriculum continued after its last saved phase, not from phase 1
    assert int(after[0]['phase_index']) == int(before[-1]['phase_index']) + 1 and after[0]['source'] != 'goal'
    assert phases[0]['source'] == 'goal' and len(phases) >= 2                # phases advanced
    assert [int(p['phase_index']) for p in phases] == list(range(1, len(phases) + 1))
    assert all(int(p['iterations']) >= 1 for p in phases)                    # outcomes were counted
    p, t, state, steps = consistent(run)
    assert state == 'done' and t == p, (p, t, state)
    assert steps[:len(killed[3])] == killed[3]
    final = status(run)
    assert final['state'] == 'done' and final['episodes_reported'] > 0
    assert final['refused_outcomes'] == 0  # 'done' itself needs the final window mastered (train_final)
    metrics = rows(run / 'metrics.csv')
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
    for figure in ('learning_curve', 'phase_scatter'):  # matplotlib: PNG and SVG (trl_tools.plots)
        img = cv2.imread(str(run / f'{figure}.png'))
        assert img is not None and img.shape[0] > 400 and img.min() < 100 and img.max() > 200  # drawn, not blank
        assert (run / f'{figure}.svg').read_text().lstrip().startswith('<?xml')
    assert list((run / 'tensorboard').glob('events.out.tfevents.*')), 'no TensorBoard events'
    assert f'tensorboard --logdir {run / "tensorboard"}' in resumed.stdout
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
    assert not no_orphans(run)


def test_a_killed_launcher_takes_its_nodes_and_workers_with_it_within_5_s(tmp_path):
    proc = _start_train(tmp_path)
    try:
        def workers_at_work():
            """The policy node's two A3C workers (found through /proc: their command lines do not name the run),
            and episodes in metrics.csv: they are past their start, stepping their sim nodes."""
            below = descendants(proc.pid)
            policy = [pid for pid in below if 'policy_node --ros-args' in cmdline(pid)]
            tree = parents()
            workers[:] = [pid for pid in below if 'spawn_main' in cmdline(pid) and tree.get(pid) in policy]
            runs = list(tmp_path.iterdir())
            metrics = runs[0] / 'metrics.csv' if runs else None
            return len(workers) == 2 and metrics is not None and metrics.exists() and metrics.stat().st_size > 200
        workers = []
        deadline = time.monotonic() + 120
        while not workers_at_work() and time.monotonic() < deadline:
            time.sleep(0.3)
        assert len(workers) == 2 and workers_at_work(), 'the A3C workers never got to work'
        run = _only_run(tmp_path)
        everything = descendants(proc.pid)
        assert len([pid for pid in everything if '--ros-args' in cmdline(pid)]) == 6  # the nodes are up
        assert set(workers) <= everything
        os.kill(proc.pid, signal.SIGKILL)  # no chance to clean up: the kernel tells the nodes (PDEATHSIG)
        killed = time.monotonic()
        names = {pid: cmdline(pid).split('/lib/')[-1][:120] for pid in everything}
        proc.communicate(timeout=30)
        ended = {}  # pid -> seconds after the kill
        while len(ended) < len(everything) and time.monotonic() - killed < 30:
            ended.update({pid: round(time.monotonic() - killed, 2) for pid in everything
                          if pid not in ended and not alive(pid)})
            time.sleep(0.05)
        took = max(ended.values(), default=0.0)
        left = {pid: names[pid] for pid in everything if pid not in ended}
        slow = sorted((t, names[pid]) for pid, t in ended.items() if t >= 5.0)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        for pid in everything if 'everything' in locals() else ():  # a failed run: leave nothing behind
            if alive(pid):
                os.kill(pid, signal.SIGKILL)
    print(f'all {len(everything)} processes of the launcher gone {took:.1f} s after its SIGKILL')
    assert not left and took < 5.0, (took, left, slow)
    assert not no_orphans(run, timeout=1)


@pytest.mark.slow  # ~50 s: the suite's start, 15 s of training, its evaluation node
def test_a_run_its_time_budget_ends_is_evaluated_by_the_suite_and_written_up(tmp_path):
    started = time.monotonic()
    out = subprocess.run([TRL, 'train', str(CONFIG), '--runs', str(tmp_path), '--max-minutes', '0.25'],
                         capture_output=True, text=True, timeout=240)
    run = _only_run(tmp_path)
    summary = json.loads((run / 'summary.json').read_text())
    assert summary['ended'] == 'the time budget of 0.25 min is spent', out.stdout[-3000:] + out.stderr[-2000:]
    assert summary['engine'] == 'suite' and summary['final_eval'] == 'done'
    assert summary['eval_success_rate'] == json.loads((run / 'eval.json').read_text())['success_rate']
    assert out.returncode == (0 if summary['mastered'] else 1)
    assert f'continue with: trl train --resume {run}' in out.stdout
    assert not no_orphans(run)
    print(f'a suite run of a 15 s budget, evaluated and written up, in {time.monotonic() - started:.0f} s')
