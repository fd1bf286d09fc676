"""Fault injection: SIGKILL each node of a training once, mid-phase, resume after each kill, and train to the
end. After every kill the run's files agree (issue: crash-consistent checkpoints):
- curriculum.json's phases_done P and tendency.pt's trained_phase T: T == P or T == P + 1 (the tendency's save
  comes first; a resumed curriculum that redoes phase T makes the tendency node roll back, and then T == P);
- policy.pt loads, and was saved on the way out whenever another node was the one killed; metrics.csv's
  env_steps never run backwards, within a segment or across a resume;
- the launcher exits 1 naming the killed node.
At the end: the curriculum is done, T == P, and the evaluation ran."""
import json
import os
import pathlib
import signal
import subprocess
import time

import pytest
import torch

from helpers.ros_proc import REPO
from trl_learning.training_stats import read_metrics

pytestmark = pytest.mark.ros
CONFIG = REPO / 'tests' / 'data' / 'maze5_system.yaml'
TRL = str(REPO / 'ros2_ws/install/trl_tools/lib/trl_tools/trl')
# executable -> the launcher's name for it (sim_node: worker 0's)
VICTIMS = {'tendency_node': 'tendency_node', 'curriculum_node': 'curriculum_node', 'policy_node': 'policy_node',
           'sim_node': 'sim_worker0'}


def _pid_of(node: str, run_dir: pathlib.Path):
    """The pid of a node of this run (its command line names the node's executable and the run folder)."""
    for proc in pathlib.Path('/proc').iterdir():
        if not proc.name.isdigit():
            continue
        try:
            cmd = (proc / 'cmdline').read_bytes().replace(b'\0', b' ').decode(errors='replace')
        except OSError:
            continue
        if f'/{node} ' in cmd and str(run_dir.name) in cmd and (node != 'sim_node' or 'worker0' in cmd):
            return int(proc.name)
    return None


def _status(run_dir):
    try:
        return json.loads((run_dir / 'status.json').read_text())
    except (OSError, ValueError):
        return {}


def _wait(predicate, timeout, what):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.2)
    raise AssertionError(f'timed out after {timeout} s waiting for {what}')


def _consistent(run_dir):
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


def _train(args, log):
    return subprocess.Popen([TRL, 'train', *args], stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
                            env=dict(os.environ, PYTHONUNBUFFERED='1'))


@pytest.mark.timeout(1500)  # an end-to-end run: minutes under load
def test_sigkill_each_node_once_then_resume_to_the_end(tmp_path):
    runs = tmp_path / 'runs'
    logs = []
    proc = None
    try:
        for round_, (victim, label) in enumerate(VICTIMS.items()):
            segment_start = time.time()
            log = open(tmp_path / f'launcher{round_}.log', 'w+')
            logs.append(log)
            if round_ == 0:
                proc = _train([str(CONFIG), '--runs', str(runs)], log)
                run_dir = _wait(lambda: next(iter(runs.glob('maze5-*')), None) if runs.exists() else None, 60,
                                'the run folder')
                before = (0, [])
            else:
                proc = _train(['--resume', str(run_dir)], log)
            # mid-phase: the curriculum is training a phase after the one it resumed from
            done_before = before[0]
            # (a status written by this segment: the file of the killed one says 'training' too)
            _wait(lambda: _status(run_dir).get('state') == 'training'
                  and _status(run_dir).get('wall_time', 0) > segment_start
                  and _status(run_dir).get('phase_index', 0) > max(done_before, 1), 240,
                  f'a phase to train before killing {victim}')
            pid = _wait(lambda: _pid_of(victim, run_dir), 30, f'the {victim} process')
            os.kill(pid, signal.SIGKILL)
            killed_at = time.time()
            rc = proc.wait(timeout=90)
            log.seek(0)
            out = log.read()
            assert rc == 1, out
            assert any(f'{label} killed by SIGKILL' in line for line in out.splitlines()), out[-2000:]
            p, t, state, steps = _consistent(run_dir)
            assert steps and (not before[1] or steps[0] == before[1][0])  # the same file, grown
            if victim != 'policy_node':  # the policy saved on its way out, with a peer dead and its calls hanging
                assert (run_dir / 'policy.pt').stat().st_mtime >= killed_at, f'no policy.pt saved after {victim}'
            before = (p, steps)
        log = open(tmp_path / 'launcher-final.log', 'w+')
        logs.append(log)
        proc = _train(['--resume', str(run_dir)], log)
        rc = proc.wait(timeout=600)
        log.seek(0)
        out = log.read()
        assert rc == 0, out[-3000:]
        p, t, state, steps = _consistent(run_dir)
        assert state == 'done' and t == p, (p, t, state)
        assert steps[-1] >= before[1][-1]
        assert json.loads((run_dir / 'eval.json').read_text())['episodes'] > 0
    finally:
        if proc is not None and proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        for log in logs:
            log.close()
