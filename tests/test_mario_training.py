"""Super Mario Bros. through the whole node suite (`trl train`, tests/data/mario_system.yaml): the curriculum
starts from the shipped goal, the emulator's snapshots travel through the curriculum, policy and sim nodes and
into curriculum.json, and the task-start curve carries the completion degree (progress_extra x over 1-1)."""
import csv
import json
import subprocess

import pytest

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
    curriculum = json.loads((run / 'curriculum.json').read_text())
    assert all(e.get('snapshot') for e in curriculum['current'])  # the start states keep their snapshots
    final = json.loads((run / 'eval.json').read_text())
    assert 0.0 <= final['mean_progress'] <= 1.0
    assert f'(mean completion {100 * final["mean_progress"]:.0f} %)' in out.stdout
    assert json.loads((run / 'summary.json').read_text())['eval_mean_progress'] == final['mean_progress']
    assert (run / 'learning_curve.png').stat().st_size > 1000
