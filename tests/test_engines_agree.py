"""One spec, two engines, one algorithm: the same run under `--engine suite` and `--engine embedded`, with a
scripted deterministic policy, writes the same curriculum row for row.

The policy is made deterministic without touching the product: a sitecustomize on PYTHONPATH (every process of
either engine inherits it, the spawned A3C workers too) replaces trl_learning.networks.sample_actions with one
constant action. Then every episode's outcome depends on its start state alone, not on the policy's training or
on which lane ran it when, so whatever differs between the engines' files is a difference in the algorithm's
code path: the curriculum's random walks, Alg. 2's candidates and their SuccessRate, the phases, the retries.
What is a timing stays out of the comparison (wall_time, and the env steps of the uncounted idle starts).
"""
import csv
import json
import os
import subprocess

import pytest
import yaml

from helpers.train_run import CONFIG, TRL

HOOK = '''import os
if os.environ.get('TRL_TEST_CONSTANT_ACTION'):
    import torch
    import trl_learning.networks as networks
    action = int(os.environ['TRL_TEST_CONSTANT_ACTION'])
    networks.sample_actions = lambda logits: torch.full(logits.shape[:-1], action, dtype=torch.long)
'''
TIMINGS = ('wall_time', 'train_env_steps')  # phases.csv columns that depend on when things ran


def _spec(tmp_path):
    data = yaml.safe_load(CONFIG.read_text())
    data['trl_train'].update(max_minutes=4.0)
    data['/**/sim_node']['ros__parameters'].update(max_steps=20)
    # Eq. 4 takes N_i, which counts episodes: fixed walks keep the walks off it (a phase's N_i is its budget
    # here anyway: a constant policy masters none)
    data['/**/curriculum_node']['ros__parameters'].update(
        phase_size=4, success_rollouts=3, phase_episode_budget=40, step_size_mode='fixed', fixed_step_size=2,
        max_walk_steps=4, max_failed_extensions=2)
    data['/**/policy_node']['ros__parameters'].update(eval_every_steps=0)
    path = tmp_path / 'agree.yaml'
    path.write_text(yaml.safe_dump(data))
    return path


def _run(tmp_path, spec, engine):
    hook = tmp_path / 'hook'
    hook.mkdir(exist_ok=True)
    (hook / 'sitecustomize.py').write_text(HOOK)
    env = dict(os.environ, TRL_TEST_CONSTANT_ACTION='2',  # east: from some cells of the exit's row it succeeds
               PYTHONPATH=f'{hook}{os.pathsep}{os.environ.get("PYTHONPATH", "")}')
    runs = tmp_path / f'runs-{engine}'
    out = subprocess.run([TRL, 'train', str(spec), '--engine', engine, '--runs', str(runs)], capture_output=True,
                         text=True, timeout=400, env=env, cwd=tmp_path)
    [run] = [p for p in runs.iterdir() if p.is_dir()]
    assert out.returncode == 1 and 'the curriculum failed' in out.stdout, out.stdout[-3000:] + out.stderr[-2000:]
    return run


def _rows(path, drop=()):
    with path.open() as f:
        return [{k: v for k, v in row.items() if k not in drop} for row in csv.DictReader(f)]


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_the_same_spec_under_both_engines_writes_the_same_curriculum(tmp_path):
    spec = _spec(tmp_path)
    embedded, suite = _run(tmp_path, spec, 'embedded'), _run(tmp_path, spec, 'suite')
    for name in ('params.yaml', 'launcher.yaml', 'goal.yaml'):  # the same spec, resolved the same
        assert (embedded / name).read_text() == (suite / name).read_text(), name
    phases = _rows(embedded / 'phases.csv', TIMINGS)
    assert phases == _rows(suite / 'phases.csv', TIMINGS)
    assert len(phases) >= 2 and int(phases[-1]['candidates']) > 0  # walks were made and candidates measured
    assert _rows(embedded / 'phase_states.csv') == _rows(suite / 'phase_states.csv')
    keep = ('phases_done', 'current', 'n_i', 'earlier_n', 'failures', 'keyframes_used')
    one, other = (json.loads((r / 'curriculum.json').read_text()) for r in (embedded, suite))
    assert {k: one[k] for k in keep} == {k: other[k] for k in keep}
    assert one['status'] == other['status'] == 'failed'  # not 'training': the curriculum ended
    assert json.loads((embedded / 'status.json').read_text())['state'] == 'failed'
    assert json.loads((suite / 'status.json').read_text())['state'] == 'failed'
