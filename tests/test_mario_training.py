"""Super Mario Bros. through the whole node suite (`trl train`, tests/data/mario_system.yaml): the curriculum
starts from the shipped goal, the emulator's snapshots travel through the curriculum, policy and sim nodes, and
the task-start curve carries the completion degree (progress_extra x over 1-1). Not asserted: that phase 1 ends
within the budget (curriculum.json is written after a phase; under load it may not be)."""
import csv
import json
import subprocess

import pytest
import yaml

from helpers.ros_proc import REPO
from helpers.train_run import TRL

pytestmark = pytest.mark.ros
CONFIG = REPO / 'tests' / 'data' / 'mario_system.yaml'


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_mario_trains_through_the_suite_and_its_curve_has_the_completion_degree(tmp_path):
    out = subprocess.run([TRL, 'train', str(CONFIG), '--runs', str(tmp_path), '--budget-steps', '1200'],
                         capture_output=True, text=True, timeout=540)
    assert out.returncode in (0, 1), out.stdout[-3000:] + out.stderr[-3000:]  # 1: not mastered, as expected
    [run] = list(tmp_path.iterdir())
    with open(run / 'task_start_eval.csv', newline='') as f:
        rows = list(csv.DictReader(f))
    assert rows and all(0.0 <= float(r['mean_progress']) <= 1.0 for r in rows), rows
    assert any(float(r['mean_progress']) > 0.0 for r in rows)  # Mario walks off his start in sampled episodes
    # the curriculum's start states (snapshots) reached the sim node: phase 1's states lie near the shipped goal,
    # and its episodes were played from them (a state without its snapshot is refused, and the run would fail)
    goal_x = yaml.safe_load((run / 'goal.yaml').read_text())[0]['extras']['x']
    with open(run / 'phase_states.csv', newline='') as f:
        starts = [r for r in csv.DictReader(f) if r['phase_index'] == '1']
    assert starts and all(abs(float(r['x']) - goal_x) < 4 for r in starts)
    with open(run / 'metrics.csv', newline='') as f:
        assert any(r['phase_index'] == '1' and r['start_id'] != '0' for r in csv.DictReader(f))
    final = json.loads((run / 'eval.json').read_text())
    assert 0.0 <= final['mean_progress'] <= 1.0
    assert f'(mean completion {100 * final["mean_progress"]:.0f} %)' in out.stdout
    assert json.loads((run / 'summary.json').read_text())['eval_mean_progress'] == final['mean_progress']
    assert (run / 'learning_curve.png').stat().st_size > 1000
    # Table 2's transfer: the policy on 1-3 (its own sim node, 1-3's completion span), eval.json untouched
    before = (run / 'eval.json').read_text()
    other = subprocess.run([TRL, 'eval', str(run), '--task', 'mario1-3', '--episodes', '2'],
                           capture_output=True, text=True, timeout=300)
    assert other.returncode == 0, other.stdout[-3000:] + other.stderr[-3000:]
    transfer = json.loads((run / 'eval-mario1-3.json').read_text())
    assert transfer['episodes'] == 2 and 0.0 <= transfer['mean_progress'] <= 1.0
    assert 'trl eval: mario1-3 (a policy trained on mario): success rate' in other.stdout
    assert (run / 'eval.json').read_text() == before
    refused = subprocess.run([TRL, 'eval', str(run), '--task', 'mario1-4'], capture_output=True, text=True,
                             timeout=120)
    assert refused.returncode == 2 and 'level 1-4: its length is not measured' in refused.stderr, refused.stderr
