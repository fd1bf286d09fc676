"""`trl train --engine embedded` (trl_tools.embedded): the suite's run in one process tree.

- a run to the end on the system test's 5 x 5 maze writes the suite's run folder (the same files, summary.json
  naming its engine), its workers really train from the curriculum's tickets with hints, and nothing is left
  running;
- a run interrupted under one engine resumes under the other and back (slow: it starts the node suite);
- what the embedded engine cannot do is refused in one line before a run folder is made.
"""
import json
import os
import signal
import subprocess

import pytest
import yaml

from helpers.train_run import CONFIG, TRL, consistent, no_orphans, rows, status, wait_for

SUITE_FILES = {'params.yaml', 'launcher.yaml', 'params.session.yaml', 'goal.yaml', 'policy.pt', 'tendency.pt',
               'curriculum.json', 'metrics.csv', 'phases.csv', 'phase_states.csv', 'status.json', 'eval.json',
               'summary.json', 'task_start_eval.csv', 'learning_curve.png', 'phase_scatter.png'}


def _train(tmp_path, *extra, timeout=600):
    return subprocess.run([TRL, 'train', *extra], capture_output=True, text=True, timeout=timeout,
                          env=dict(os.environ, PYTHONUNBUFFERED='1'), cwd=tmp_path)


def _only_run(root):
    runs = [p for p in root.iterdir() if p.is_dir()]
    assert len(runs) == 1, runs
    return runs[0]


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_an_embedded_run_writes_the_suites_run_folder_and_trains_from_the_curriculum(tmp_path):
    runs = tmp_path / 'runs'
    out = _train(tmp_path, str(CONFIG), '--engine', 'embedded', '--runs', str(runs))
    run = _only_run(runs)
    summary = json.loads((run / 'summary.json').read_text())
    assert out.returncode == (0 if summary['mastered'] else 1), out.stdout[-3000:] + out.stderr[-2000:]
    assert summary['engine'] == 'embedded' and summary['ended'] == 'the curriculum is done'
    assert SUITE_FILES <= {p.name for p in run.iterdir()}
    assert {'policy_node.log', 'curriculum_node.log'} <= {p.name for p in (run / 'logs').iterdir()}
    assert any(line.startswith('trl train: maze5, variant trl, 2 workers, engine embedded; run folder')
               for line in out.stdout.splitlines()[:3])
    assert 'phase 1 ' in out.stdout and 'hint rate' in out.stdout  # the suite's progress line
    metrics = rows(run / 'metrics.csv')
    phases = {int(r['phase_index']) for r in metrics}
    assert len(phases - {0}) >= 2  # episodes from the curriculum's tickets, counted for their phases
    # hints computed in the spawned workers from the weights published after phase 1's update: not zero
    assert any(float(r['tendency_return']) != 0.0 for r in metrics if int(r['phase_index']) >= 2)
    assert len(rows(run / 'phases.csv')) >= 2 and status(run)['state'] == 'done'
    p, t, state, _ = consistent(run)
    assert state == 'done' and t >= 2
    assert not no_orphans(run)
    evaluated = subprocess.run([TRL, 'eval', str(run), '--engine', 'embedded', '--episodes', '5'],
                               capture_output=True, text=True, timeout=300)
    assert evaluated.returncode == 0, evaluated.stderr[-2000:]
    assert 'success rate' in evaluated.stdout and json.loads((run / 'eval.json').read_text())['episodes'] == 5


def _interrupt_after(proc, runs, phases, timeout=300):
    """SIGINT (Ctrl-C) once the run in `runs` has `phases` more rows in phases.csv than when asked."""
    def run_folder():
        found = [p for p in runs.iterdir() if p.is_dir()] if runs.exists() else []
        return found[0] if found else None
    run = wait_for(run_folder, 120, 'the run folder')
    before = len(rows(run / 'phases.csv')) if (run / 'phases.csv').exists() else 0
    try:
        wait_for(lambda: (run / 'phases.csv').exists() and len(rows(run / 'phases.csv')) >= before + phases,
                 timeout, f'{phases} more phases')
        os.kill(proc.pid, signal.SIGINT)
        out, _ = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    return run, out


def _start(*args):
    return subprocess.Popen([TRL, 'train', *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True, env=dict(os.environ, PYTHONUNBUFFERED='1'))


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.timeout(1800)
def test_a_run_interrupted_under_one_engine_resumes_under_the_other_and_back(tmp_path):
    runs = tmp_path / 'runs'
    run, out = _interrupt_after(_start(str(CONFIG), '--engine', 'embedded', '--runs', str(runs)), runs, 2)
    assert 'stopped by Ctrl-C; continue with: trl train --resume' in out, out[-2000:]
    first = consistent(run)
    steps_before = int(rows(run / 'metrics.csv')[-1]['env_steps'])
    # the node suite goes on from the embedded engine's checkpoints: one more phase, then Ctrl-C again
    proc = _start('--resume', str(run), '--engine', 'suite')
    run, out = _interrupt_after(proc, runs, 1)
    assert proc.returncode == 130, out[-3000:]
    second = consistent(run)
    assert second[0] > first[0] and second[3][:len(first[3])] == first[3]  # phases on, the same metrics grown
    assert f'resuming after phase {first[0]}' in (run / 'logs' / 'curriculum_node.log').read_text()
    assert int(rows(run / 'metrics.csv')[-1]['env_steps']) > steps_before
    # and back: the embedded engine finishes what the suite left
    done = subprocess.run([TRL, 'train', '--resume', str(run), '--engine', 'embedded'], capture_output=True,
                          text=True, timeout=900)
    summary = json.loads((run / 'summary.json').read_text())
    assert done.returncode == (0 if summary['mastered'] else 1), done.stdout[-3000:] + done.stderr[-2000:]
    assert summary['engine'] == 'embedded' and consistent(run)[0] >= second[0]
    assert not no_orphans(run)


@pytest.mark.parametrize('args,needle', [
    (['--engine', 'embedded', '--drivers', 'external'], 'the embedded engine runs simulated tasks only'),
    (['--engine', 'embedded', '--record'], 'the embedded engine publishes no topics to record'),
    (['--engine', 'turbo'], '--engine turbo: one of suite, embedded'),
])
def test_what_the_embedded_engine_cannot_do_is_refused_before_a_run_folder_is_made(tmp_path, args, needle):
    runs = tmp_path / 'runs'
    out = _train(tmp_path, str(CONFIG), '--runs', str(runs), *args, timeout=120)
    assert out.returncode == 2 and needle in out.stderr, out.stderr
    assert len([line for line in out.stderr.splitlines() if line.startswith('trl train:')]) == 1
    assert not runs.exists() or not list(runs.iterdir())


def test_an_unknown_config_key_is_refused_naming_the_nearest_parameter(tmp_path):
    config = yaml.safe_load(CONFIG.read_text())
    config['/**/curriculum_node']['ros__parameters']['phase_sise'] = 6
    path = tmp_path / 'typo.yaml'
    path.write_text(yaml.safe_dump(config))
    out = _train(tmp_path, str(path), '--engine', 'embedded', '--runs', str(tmp_path / 'runs'), timeout=120)
    assert out.returncode == 2, out.stdout[-2000:] + out.stderr[-2000:]
    assert "/**/curriculum_node: unknown parameter 'phase_sise'; did you mean phase_size?" in out.stderr


def test_an_interrupted_embedded_run_is_evaluated_leaves_no_process_and_says_how_to_go_on(tmp_path):
    runs = tmp_path / 'runs'
    proc = _start(str(CONFIG), '--engine', 'embedded', '--runs', str(runs))
    run, out = _interrupt_after(proc, runs, 1)
    assert proc.returncode == 130, out[-2000:]
    assert f'trl train: stopped by Ctrl-C; continue with: trl train --resume {run}' in out
    assert (run / 'policy.pt').is_file() and consistent(run)[0] >= 1
    summary = json.loads((run / 'summary.json').read_text())  # a stop ends with the files of any end
    evaluated = json.loads((run / 'eval.json').read_text())
    assert summary['ended'] == 'stopped by Ctrl-C' and summary['final_eval'] == 'done'
    assert summary['eval_success_rate'] == evaluated['success_rate']
    assert summary['eval_episodes'] == evaluated['episodes']
    assert summary['mastered'] == (evaluated['success_rate'] >= summary['mastery_threshold'])
    assert not no_orphans(run)


def test_a_run_its_time_budget_ends_is_evaluated_written_up_and_resumable(tmp_path):
    runs = tmp_path / 'runs'
    # 15 s: past the first checkpoint even beside another training (6 s was not, on 2 cores)
    out = _train(tmp_path, str(CONFIG), '--engine', 'embedded', '--runs', str(runs), '--max-minutes', '0.25',
                 timeout=240)
    run = _only_run(runs)
    summary = json.loads((run / 'summary.json').read_text())
    assert summary['ended'] == 'the time budget of 0.25 min is spent', out.stdout[-3000:] + out.stderr[-2000:]
    assert summary['final_eval'] == 'done'
    assert summary['eval_episodes'] == yaml.safe_load(CONFIG.read_text())['trl_train']['eval_episodes']
    assert out.returncode == (0 if summary['mastered'] else 1)
    assert f'continue with: trl train --resume {run}' in out.stdout
    assert status(run)['state'] != 'done'  # the curriculum did not end it: a resume goes on where it stopped
    assert (run / 'learning_curve.png').is_file() and not no_orphans(run)


@pytest.mark.slow  # a run of its own to Ctrl-C (~20 s): the fast tier has the evaluated stop above
def test_no_final_eval_ends_a_stopped_run_with_its_summary_and_no_evaluation(tmp_path):
    runs = tmp_path / 'runs'
    proc = _start(str(CONFIG), '--engine', 'embedded', '--runs', str(runs), '--no-final-eval')
    run, out = _interrupt_after(proc, runs, 1)
    assert proc.returncode == 130, out[-2000:]
    summary = json.loads((run / 'summary.json').read_text())
    assert summary['final_eval'] == 'skipped: --no-final-eval' and summary['ended'] == 'stopped by Ctrl-C'
    assert summary['mastered'] is None and 'eval_success_rate' not in summary
    assert not (run / 'eval.json').exists() and 'evaluating from the task start' not in out


@pytest.mark.slow
def test_a_second_ctrl_c_skips_the_final_evaluation_and_the_summary_says_so(tmp_path):
    runs = tmp_path / 'runs'
    # an evaluation of a million episodes: only the second Ctrl-C ends it
    proc = _start(str(CONFIG), '--engine', 'embedded', '--runs', str(runs), '--eval-episodes', '1000000')
    try:
        run = wait_for(lambda: next((p for p in runs.iterdir() if p.is_dir()), None) if runs.exists() else None,
                       120, 'the run folder')
        wait_for(lambda: (run / 'policy.pt').is_file(), 240, 'a first checkpoint')
        os.kill(proc.pid, signal.SIGINT)
        lines = []
        for line in proc.stdout:  # the second Ctrl-C once the evaluation has begun
            lines.append(line)
            if 'evaluating from the task start (Ctrl-C again skips it)' in line:
                os.kill(proc.pid, signal.SIGINT)
                break
        out = ''.join(lines) + proc.communicate(timeout=120)[0]
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, out[-2000:]
    summary = json.loads((run / 'summary.json').read_text())
    assert summary['final_eval'] == 'skipped: stopped by Ctrl-C' and summary['ended'] == 'stopped by Ctrl-C'
    assert not (run / 'eval.json').exists()  # a cut evaluation writes none: it would pass for the whole one
    assert f'continue with: trl train --resume {run}' in out and not no_orphans(run)
