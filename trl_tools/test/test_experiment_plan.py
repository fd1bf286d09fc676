"""The experiment runner's plans (no processes): what a new plan holds, what a resume may add, and the
one-line refusals."""
import json

import pytest

from trl_tools import experiment


def test_a_plan_holds_the_experiments_defaults_and_a_resume_only_adds():
    plan = experiment.make_plan('ablation', seeds=2, tasks=['maze7'], budget_steps=4000)
    assert plan.variants == ['trl', 'rcg', 'neither', 'plain_a3c'] and plan.seeds == [0, 1]
    assert len(list(plan.runs())) == 8
    small = experiment.make_plan('ablation', seeds=1, tasks=['maze7'], budget_steps=4000, variants=['trl'])
    more = experiment.extend_plan(small, 3, ['plain_a3c', 'trl'])
    assert more.variants == ['trl', 'plain_a3c'] and more.seeds == [0, 1, 2] and more.budget_steps == 4000
    assert experiment.extend_plan(small, None, None) == small
    with pytest.raises(ValueError, match='--seeds 0: the experiment has 1 already'):
        experiment.extend_plan(small, 0, None)
    with pytest.raises(ValueError, match="unknown variant 'ppo'"):
        experiment.extend_plan(small, None, ['ppo'])
    phase = experiment.make_plan('phase-admin', seeds=1, tasks=['maze7'], budget_steps=2000)
    assert phase.variants == ['administrator', 'administrator_relative', 'fixed5', 'fixed10']


def test_a_runs_config_has_the_variant_the_seed_and_the_budget(tmp_path):
    plan = experiment.make_plan('phase-admin', seeds=2, tasks=['maze7'], budget_steps=6000)
    cfg = experiment.run_config(plan, 'maze7', experiment.EXPERIMENTS['phase-admin'].variant('fixed5'), 1, tmp_path)
    assert cfg['trl_train']['until'] == 'task_start' and cfg['trl_train']['max_env_steps'] == 6000
    curriculum = cfg['/**/curriculum_node']['ros__parameters']
    assert curriculum['step_size_mode'] == 'fixed' and curriculum['fixed_step_size'] == 5 and curriculum['seed'] == 1
    assert cfg['/**/policy_node']['ros__parameters']['a3c']['seed'] == 1
    assert cfg['/**/tendency_node']['ros__parameters']['seed'] == 1


def test_a_resume_refuses_another_budget_and_a_folder_that_is_no_experiment(tmp_path, capsys):
    results = tmp_path / 'ablation'
    results.mkdir()
    plan = experiment.make_plan('ablation', seeds=1, tasks=['maze7'], budget_steps=4000, variants=['trl'])
    import dataclasses
    (results / 'experiment.json').write_text(json.dumps(dataclasses.asdict(plan)))
    assert experiment.experiment(None, budget_steps=8000, resume=str(results)) == 2
    assert 'keeps its tasks and budget' in capsys.readouterr().err
    assert experiment.experiment('phase-admin', resume=str(results)) == 2
    assert 'that is experiment ablation, not phase-admin' in capsys.readouterr().err
    (results / 'experiment.json').write_text('{"experiment": "ablation"')
    assert experiment.experiment(None, resume=str(results)) == 2
    assert 'experiment.json: corrupt' in capsys.readouterr().err
    assert experiment.experiment('ablation', tasks=['maze7'], results_root=str(tmp_path)) == 2
    assert 'holds an experiment already' in capsys.readouterr().err
