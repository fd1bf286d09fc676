"""The baselines of the paper's Fig. 6 and Table 2 through the whole node suite (`trl train --variant
data_efficient | pbrs_demo | curiosity` on the system test's maze5): the spy of the real system, that each runs
with no curriculum and no tendency node, so no hints and no phases, and that what defines it reaches the
learner: episodes that start on the demonstration, a shaping term, an intrinsic reward."""
import csv
import subprocess

import pytest

from helpers.train_run import CONFIG, TRL
from trl_common.state_files import save_states
from trl_sim.maze import demonstration
from trl_tools import launch_plan
from trl_tools.train import _make_task

pytestmark = pytest.mark.ros


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_the_baselines_train_through_the_suite_without_hints_or_phases(tmp_path):
    demo = save_states(tmp_path / 'demo.yaml', demonstration(_make_task(launch_plan.task_config(str(CONFIG)))))
    extra = {'data_efficient': ['--demonstrations', str(demo)], 'pbrs_demo': ['--demonstrations', str(demo)],
             'curiosity': []}
    for variant, args in extra.items():
        runs = tmp_path / variant
        out = subprocess.run([TRL, 'train', str(CONFIG), '--variant', variant, *args, '--runs', str(runs),
                              '--budget-steps', '1500'], capture_output=True, text=True, timeout=280)
        assert out.returncode in (0, 1), variant + out.stdout[-3000:] + out.stderr[-3000:]
        [run] = list(runs.iterdir())
        logs = {p.name for p in (run / 'logs').iterdir()}
        assert 'policy_node.log' in logs and not {'curriculum_node.log', 'tendency_node.log'} & logs, logs
        assert not (run / 'phases.csv').exists() and not (run / 'curriculum.json').exists()
        with open(run / 'metrics.csv', newline='') as f:
            rows = list(csv.DictReader(f))
        assert rows and all(r['hinted_steps'] == '0' and r['phase_index'] == '0' for r in rows), variant
        beyond = [float(r['tendency_return']) for r in rows]  # the reward beyond the task's
        if variant == 'data_efficient':
            assert any(r['start_id'] != '0' for r in rows) and not any(beyond)
        else:
            assert all(r['start_id'] == '0' for r in rows)
        if variant == 'pbrs_demo':
            assert any(beyond)
        if variant == 'curiosity':
            assert all(b > 0 for b in beyond)  # ICM's error is positive on every step
        assert (run / 'eval.json').exists()
