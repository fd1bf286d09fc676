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


def _cells(path):
    from trl_common.state_files import load_states
    from trl_sim.maze import Maze
    return [(name, int(s.extra_values[0]), int(s.extra_values[1]))
            for name, s in load_states(path, Maze(7).get_state(), 'keyframe')]


def test_the_keyframes_experiments_sets_are_written_to_the_results(tmp_path):
    """maze100 runs with its shipped 8 (+ 4 misleading); a maze that ships none (maze11) with 2 along its
    shortest path (+ 2 misleading, the 'at least 2'); both files stay in the results; a MuJoCo task is refused."""
    from trl_sim.maze import Maze, load_keyframes
    exp = experiment.EXPERIMENTS['keyframes']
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
    exp = experiment.EXPERIMENTS['demonstrations']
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
