"""The experiment runner's plans (no processes): what a new plan holds, what a resume may add, and the
one-line refusals."""
import csv
import dataclasses
import json
import pathlib

import pytest

from trl_tools import experiment, experiment_catalog


def test_a_plan_holds_the_experiments_defaults_and_a_resume_only_adds():
    plan = experiment.make_plan('ablation', seeds=2, tasks=['maze7'], budget_steps=4000)
    assert plan.variants == ['trl', 'rcg', 'neither', 'plain_a3c'] and plan.seeds == [0, 1]
    assert len(list(plan.runs())) == 8
    small = experiment.make_plan('ablation', seeds=1, tasks=['maze7'], budget_steps=4000, variants=['trl'])
    more = experiment.extend_plan(small, 3, ['plain_a3c', 'trl'])
    assert more.variants == ['trl', 'plain_a3c'] and more.seeds == [0, 1, 2] and more.budget_steps == 4000
    assert experiment.extend_plan(small, None, None) == small
    longer = experiment.extend_plan(small, None, None, max_minutes=45)  # a slower machine: a longer time cap
    assert longer.max_minutes == 45.0 and dataclasses.replace(longer, max_minutes=None) == small
    with pytest.raises(ValueError, match='--max-minutes 0: must be > 0'):
        experiment.extend_plan(small, None, None, max_minutes=0)
    with pytest.raises(ValueError, match='--seeds 0: the experiment has 1 already'):
        experiment.extend_plan(small, 0, None)
    with pytest.raises(ValueError, match="unknown variant 'ppo'"):
        experiment.extend_plan(small, None, ['ppo'])
    phase = experiment.make_plan('phase-admin', seeds=1, tasks=['maze7'], budget_steps=2000)
    assert phase.variants == ['administrator', 'administrator_relative', 'fixed5', 'fixed10']


def test_a_runs_config_has_the_variant_the_seed_and_the_budget(tmp_path):
    plan = experiment.make_plan('phase-admin', seeds=2, tasks=['maze7'], budget_steps=6000)
    fixed5 = experiment_catalog.EXPERIMENTS['phase-admin'].variant('fixed5')
    cfg = experiment.run_config(plan, 'maze7', fixed5, 1, tmp_path)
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
    assert 'keeps its tasks, budget' in capsys.readouterr().err
    for flags in ({'workers': 4}, {'envs': 8}):
        assert experiment.experiment(None, resume=str(results), **flags) == 2
        assert 'keeps its tasks, budget, workers and environments per worker' in capsys.readouterr().err
    assert experiment.experiment(None, resume=str(results), max_minutes=-1) == 2
    assert '--max-minutes -1: must be > 0' in capsys.readouterr().err
    assert experiment.experiment('phase-admin', resume=str(results)) == 2
    assert 'that is experiment ablation, not phase-admin' in capsys.readouterr().err
    (results / 'experiment.json').write_text('{"experiment": "ablation"')
    assert experiment.experiment(None, resume=str(results)) == 2
    assert 'experiment.json: corrupt' in capsys.readouterr().err
    assert experiment.experiment('ablation', tasks=['maze7'], results_root=str(tmp_path)) == 2
    assert 'holds an experiment already' in capsys.readouterr().err


def _cells(path):
    from trl_common.state_files import load_states
    from trl_sim.maze import Maze
    return [(name, int(s.extra_values[0]), int(s.extra_values[1]))
            for name, s in load_states(path, Maze(7).get_state(), 'keyframe')]


def test_the_keyframes_experiments_sets_are_written_to_the_results(tmp_path):
    """maze100 runs with its shipped 8 (+ 4 misleading); a maze that ships none (maze11) with 2 along its
    shortest path (+ 2 misleading, the 'at least 2'); both files stay in the results; a MuJoCo task is refused."""
    from trl_sim.maze import Maze, load_keyframes
    exp = experiment_catalog.EXPERIMENTS['keyframes']
    plan = experiment.make_plan('keyframes', seeds=1, tasks=['maze11', 'maze100'], budget_steps=200_000)
    for task in ('maze11', 'maze100'):
        for variant in ('keyframes', 'misleading'):
            cfg = experiment.run_config(plan, task, exp.variant(variant), 0, tmp_path)
            assert cfg['trl_train']['keyframes'] == str(tmp_path / (
                f'keyframes-{task}' + ('-misleading' if variant == 'misleading' else '') + '.yaml'))
    shipped = [(n, int(s.extra_values[0]), int(s.extra_values[1])) for n, s in load_keyframes(Maze(100))]
    assert _cells(tmp_path / 'keyframes-maze100.yaml') == shipped
    mixed = _cells(tmp_path / 'keyframes-maze100-misleading.yaml')
    assert mixed[:8] == shipped and len(mixed) == 12 and all(n.startswith('misleading') for n, *_ in mixed[8:])
    assert _cells(tmp_path / 'keyframes-maze11.yaml') == [('1/3 of the way', 6, 8), ('2/3 of the way', 4, 2)]
    small = _cells(tmp_path / 'keyframes-maze11-misleading.yaml')
    assert small[:2] == _cells(tmp_path / 'keyframes-maze11.yaml') and len(small) == 4
    grasp = experiment.make_plan('keyframes', seeds=1, tasks=['grasp'], budget_steps=200_000)
    with pytest.raises(ValueError, match="task grasp: the keyframes experiment's sets are made for mazes only"):
        experiment.run_config(grasp, 'grasp', exp.variant('keyframes'), 0, tmp_path)


def test_the_demonstrations_experiment_feeds_trl_and_the_baselines_the_same_states(tmp_path):
    """Fig. 6's fairness: TRL's reasonable keyframes are states of the reasonable demonstration (the shortest
    path), its unreasonable keyframes states of the unreasonable one (the path with side trips to the detour
    cells, which are the extra keyframes); every variant's config names its file in the results."""
    exp = experiment_catalog.EXPERIMENTS['demonstrations']
    plan = experiment.make_plan('demonstrations', seeds=1, tasks=['maze11'], budget_steps=200_000)
    assert plan.variants == ['trl', 'trl_unreasonable', 'data_efficient', 'data_efficient_unreasonable', 'pbrs',
                             'pbrs_unreasonable']
    launchers = {v: experiment.run_config(plan, 'maze11', exp.variant(v), 0, tmp_path)['trl_train']
                 for v in plan.variants}
    assert launchers['trl']['keyframes'] == str(tmp_path / 'keyframes-maze11.yaml')
    assert launchers['trl_unreasonable']['keyframes'] == str(tmp_path / 'keyframes-maze11-detour.yaml')
    for v, file in (('data_efficient', 'demonstration-maze11.yaml'), ('pbrs', 'demonstration-maze11.yaml'),
                    ('data_efficient_unreasonable', 'demonstration-maze11-detour.yaml'),
                    ('pbrs_unreasonable', 'demonstration-maze11-detour.yaml')):
        assert launchers[v]['demonstrations'] == [str(tmp_path / file)]
        assert launchers[v]['variant'] == ('pbrs_demo' if v.startswith('pbrs') else 'data_efficient')
    cells = {f: [(r, c) for _, r, c in _cells(tmp_path / f)] for f in
             ('keyframes-maze11.yaml', 'keyframes-maze11-detour.yaml', 'demonstration-maze11.yaml',
              'demonstration-maze11-detour.yaml')}
    assert set(cells['keyframes-maze11.yaml']) <= set(cells['demonstration-maze11.yaml'])
    detour_keys = cells['keyframes-maze11-detour.yaml']
    assert detour_keys[:2] == cells['keyframes-maze11.yaml'] and len(detour_keys) == 4
    assert set(detour_keys) <= set(cells['demonstration-maze11-detour.yaml'])
    assert not set(detour_keys[2:]) & set(cells['demonstration-maze11.yaml'])  # the detours are off the path


def _fake_mario_training(calls):
    """Stands in for trl train: writes a finished run folder (config, curve, summary, eval.json, a checkpoint)."""
    from trl_tools import launch_plan

    def train(config, workers=None, envs=None, run_dir=None, engine='suite'):
        calls.append(('train', run_dir))
        run = pathlib.Path(run_dir)
        cfg = launch_plan.resolve(launch_plan.task_config(config), run)
        launch_plan.write_params(cfg, run / 'params.yaml')
        (run / 'task_start_eval.csv').write_text('wall_time,env_steps,episodes,successes,success_rate,mean_steps,'
                                                 'mean_progress\n1.0,20000,10,0,0.0,168.0,0.176\n')
        (run / 'summary.json').write_text(json.dumps({'env_steps': 20500, 'eval_success_rate': 0.0,
                                                      'eval_mean_progress': 0.25, 'mastery_threshold': 0.8,
                                                      'ended': 'the budget of 20,000 env steps is spent'}))
        (run / 'eval.json').write_text(json.dumps({'episodes': 20, 'success_rate': 0.0, 'mean_progress': 0.25}))
        (run / 'policy.pt').write_bytes(b'x')
        return 1
    return train


def test_mario_table_evaluates_each_policy_on_the_other_levels_and_a_stop_there_keeps_the_training(tmp_path):
    """Table 2: every run's policy also on 1-2 and 1-3 (eval-<task>.json); a Ctrl-C in those evaluations stops
    the experiment, and its resume makes only the missing evaluations, not the hours of training again."""
    calls = []
    progress = {'mario1-2': 0.05, 'mario1-3': 0.125}

    def evaluate(run, episodes, task, engine='suite'):
        calls.append(('eval', task))
        if task == 'mario1-3' and sum(1 for c in calls if c == ('eval', 'mario1-3')) == 1:
            raise KeyboardInterrupt
        (pathlib.Path(run) / f'eval-{task}.json').write_text(json.dumps(
            {'episodes': 20, 'success_rate': 0.0, 'mean_progress': progress[task]}))
        return 0
    plan = experiment.make_plan('mario-table', budget_steps=20000, variants=['trl'])
    assert plan.tasks == ['mario'] and plan.seeds == [0]
    results = tmp_path / 'mario-table'
    assert experiment.run(plan, results, _fake_mario_training(calls), say=lambda line: None,
                          eval_fn=evaluate) == 130
    assert not (results / 'runs.csv').exists() and [c[0] for c in calls] == ['train', 'eval', 'eval']
    failing = lambda run, episodes, task, engine: calls.append(('failed', task)) or 1  # noqa: E731 (a node that died)
    assert experiment.run(plan, results, _fake_mario_training(calls), say=lambda line: None, eval_fn=failing) == 0
    assert calls[3:] == [('failed', 'mario1-3')]  # trained once; 1-3 tried again, failed, the run counted
    assert experiment.run(plan, results, _fake_mario_training(calls), say=lambda line: None, eval_fn=evaluate) == 0
    assert calls[4:] == [('eval', 'mario1-3')]  # a finished run's missing evaluation is made on a resume
    assert len(list(csv.DictReader(open(results / 'runs.csv')))) == 1
    rows = list(csv.DictReader(open(results / 'transfer.csv')))
    assert [(r['eval_task'], float(r['mean_progress'])) for r in rows] == [
        ('mario', 0.25), ('mario1-2', 0.05), ('mario1-3', 0.125)]
    table = (results / 'transfer.md').read_text()
    assert '| trl | 1 | 25 +- 0 % (100 %) | 5 +- 0 % (22 %) | 12 +- 0 % (17 %) |' in table, table
    for stem in ('success', 'completion'):  # the curve of Table 2's measure beside the success curve
        assert (results / f'mario-task-start-{stem}.png').is_file()


def test_mario_table_trains_on_mario_only():
    with pytest.raises(ValueError, match='experiment mario-table trains on mario only .* --tasks maze7'):
        experiment.make_plan('mario-table', tasks=['maze7'])


def test_an_experiment_without_transfer_tasks_writes_no_transfer_table(tmp_path):
    plan = experiment.make_plan('grasp', budget_steps=20000)
    assert experiment_catalog.EXPERIMENTS['grasp'].transfer == []
    from trl_tools import experiment_report
    (tmp_path / 'experiment.json').write_text(json.dumps({'experiment': 'grasp', 'budget_steps': plan.budget_steps}))
    assert experiment_report.write_transfer(tmp_path, [{'task': 'grasp', 'variant': 'trl', 'seed': '0'}]) == []


def test_a_resumed_experiment_makes_its_runs_from_the_task_spec_it_began_with(tmp_path, monkeypatch):
    """results/base/<task>.yaml holds the task's spec from the experiment's first run config: a shipped config
    changed since (a new option measured to help) does not reach the runs still to make."""
    from trl_tools import launch_plan
    plan = experiment.make_plan('ablation', seeds=1, tasks=['maze7'], budget_steps=4000)
    trl = experiment_catalog.EXPERIMENTS['ablation'].variant('trl')
    first = experiment.run_config(plan, 'maze7', trl, 0, tmp_path)
    assert (tmp_path / 'base' / 'maze7.yaml').is_file()
    shipped = launch_plan.task_config

    def changed(task):
        spec = shipped(task)
        spec.params('curriculum_node')['candidate_batch'] = 4
        return spec
    monkeypatch.setattr(launch_plan, 'task_config', changed)
    again = experiment.run_config(plan, 'maze7', trl, 0, tmp_path)
    assert again == first and 'candidate_batch' not in again['/**/curriculum_node']['ros__parameters']
    fresh = experiment.run_config(plan, 'maze7', trl, 0, tmp_path / 'new')  # a new experiment takes the change
    assert fresh['/**/curriculum_node']['ros__parameters']['candidate_batch'] == 4
