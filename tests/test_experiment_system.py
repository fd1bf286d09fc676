"""`trl experiment` through the real node suite: a tiny maze, 2 variants x 2 seeds, a small step budget. Every
file is written, runs.csv and summary.md agree with numbers recomputed here from the run folders alone, a resume
redoes nothing finished and reruns what was not, and bad input is refused with the known choices."""
import csv
import json
import subprocess

import cv2
import numpy as np
import pytest

from helpers.ros_proc import REPO
from helpers.train_run import TRL

CONFIG = REPO / 'tests' / 'data' / 'maze5_experiment.yaml'
RUNS = [(v, s) for v in ('trl', 'plain_a3c') for s in (0, 1)]


def _trl(*args, timeout=600):
    return subprocess.run([TRL, *map(str, args)], capture_output=True, text=True, timeout=timeout)


def _rows(path):
    with open(path, newline='') as f:
        return list(csv.DictReader(f))


def _recomputed(run):
    """runs.csv's numbers of one run folder, read straight from its files (not through experiment_report)."""
    meta = json.loads((run / 'experiment_run.json').read_text())
    summary = json.loads((run / 'summary.json').read_text())
    curve = _rows(run / 'task_start_eval.csv')
    reached = [int(r['env_steps']) for r in curve if float(r['success_rate']) >= 0.8]
    return {'steps_to_80': reached[0] if reached else None, 'final_success': summary['eval_success_rate'],
            'wall_s': meta['wall_s'], 'exit_code': meta['exit_code']}


def _cell(values, spec):
    values = [v for v in values if v is not None]
    return '-' if not values else f'{np.mean(values):{spec}} +- {np.std(values):{spec}}'


@pytest.mark.slow
@pytest.mark.timeout(1200)  # four trainings (the embedded engine, a new experiment's default): minutes under load
def test_an_experiment_writes_every_file_its_table_agrees_with_the_run_folders_and_it_resumes(tmp_path):
    out = _trl('experiment', 'ablation', '--tasks', CONFIG, '--seeds', 2, '--variants', 'trl', 'plain_a3c',
               '--budget-steps', 1200, '--results', tmp_path)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    results = tmp_path / 'ablation'
    plan = json.loads((results / 'experiment.json').read_text())
    assert plan['seeds'] == [0, 1] and plan['variants'] == ['trl', 'plain_a3c'] and plan['budget_steps'] == 1200
    rows = _rows(results / 'runs.csv')
    assert [(r['variant'], int(r['seed'])) for r in rows] == RUNS
    assert set(rows[0]) >= {'experiment', 'task', 'variant', 'seed', 'steps_to_80', 'final_success', 'wall_s'}
    for row in rows:
        run = results / f'maze5-{row["variant"]}-seed{row["seed"]}'
        for name in ('task_start_eval.csv', 'metrics.csv', 'summary.json', 'eval.json', 'experiment_run.json',
                     'learning_curve.png', 'params.yaml'):
            assert (run / name).is_file(), (run, name)
        config = (results / 'configs' / f'{run.name}.yaml').read_text()
        assert f'seed: {row["seed"]}' in config and 'until: task_start' in config
        mine = _recomputed(run)
        assert row['steps_to_80'] == ('' if mine['steps_to_80'] is None else str(mine['steps_to_80']))
        assert float(row['final_success']) == round(mine['final_success'], 4)
        assert float(row['wall_s']) == mine['wall_s'] and int(row['exit_code']) == mine['exit_code']
        assert mine['exit_code'] == (0 if mine['final_success'] >= 0.8 else 1)  # the final evaluation judges
        assert row['experiment'] == 'ablation' and row['task'] == 'maze5'
        ran = json.loads((run / 'summary.json').read_text())
        assert row['engine'] == ran['engine'] == plan['engine'] == 'embedded'  # a new experiment's default
        assert int(ran['env_steps']) >= 400  # evaluated at least once
        # the policy's own count, not the last finished episode's: a run stopped by its budget trained all of it
        assert ran['env_steps'] == json.loads((run / 'eval.json').read_text())['env_steps_trained']
        assert not ran['ended'].startswith('the budget') or ran['env_steps'] >= 1200, ran
    summary = (results / 'summary.md').read_text()
    for variant in ('trl', 'plain_a3c'):
        mine = [_recomputed(results / f'maze5-{variant}-seed{s}') for s in (0, 1)]
        reached = sum(m['steps_to_80'] is not None for m in mine)
        steps = _cell([m['steps_to_80'] for m in mine], ',.0f')
        line = (f'| maze5 | {variant} | embedded | 2 | {reached}/2 | {steps} | '
                f'{_cell([m["final_success"] for m in mine], ".2f")} | {_cell([m["wall_s"] for m in mine], ".0f")} |')
        assert line in summary, (line, summary)
    png = cv2.imread(str(results / 'maze5-task-start-success.png'))
    assert png is not None and png.shape[0] > 100 and png.std() > 0
    assert '<svg' in (results / 'maze5-task-start-success.svg').read_text()[:500]

    again = _trl('experiment', '--resume', results)
    assert again.returncode == 0, again.stdout[-2000:] + again.stderr[-2000:]
    assert again.stdout.count('finished already (runs.csv), kept') == 4 and 'trl train:' not in again.stdout
    assert _rows(results / 'runs.csv') == rows

    # interrupted during the last run's training: its row is missing, its folder half there (no summary.json, no
    # experiment_run.json, which the runner writes once trl train has returned)
    lines = (results / 'runs.csv').read_text().splitlines(keepends=True)
    (results / 'runs.csv').write_text(''.join(lines[:-1]))
    (results / 'maze5-plain_a3c-seed1' / 'summary.json').unlink()
    (results / 'maze5-plain_a3c-seed1' / 'experiment_run.json').unlink()
    third = _trl('experiment', '--resume', results)
    assert third.returncode == 0, third.stdout[-2000:] + third.stderr[-2000:]
    assert third.stdout.count('finished already') == 3 and 'maze5-plain_a3c-seed1: unfinished, started again' \
        in third.stdout
    redone = _rows(results / 'runs.csv')
    assert [(r['variant'], int(r['seed'])) for r in redone] == RUNS and redone[:3] == rows[:3]
    assert (results / 'maze5-plain_a3c-seed1' / 'summary.json').is_file()


def test_bad_experiment_input_is_refused_with_the_choices(tmp_path):
    cases = [(('experiment', 'fig9'),
              "unknown experiment 'fig9'; known: ablation, phase-admin, keyframes, demonstrations, grasp, mario-table"),
             (('experiment', 'ablation', '--tasks', 'maze7x'), "unknown task 'maze7x'; known tasks: "),
             (('experiment', 'ablation', '--variants', 'ppo'), "unknown variant 'ppo'; known: trl, rcg, neither, "
              'plain_a3c'),
             (('experiment', 'ablation', '--tasks', CONFIG, '--budget-steps', 399),
              f'--budget-steps 399: too small to evaluate from the task start even once on {CONFIG}; the minimum '
              'is 400'),
             (('experiment', 'ablation', '--seeds', 0), '--seeds 0: must be >= 1'),
             (('experiment', '--resume', tmp_path / 'nothing'), 'experiment.json: missing')]
    for args, message in cases:
        out = _trl(*args, '--results', tmp_path, timeout=60)
        assert out.returncode == 2 and message in out.stderr, (args, out.stderr)
    assert not (tmp_path / 'ablation').exists()  # nothing was started
