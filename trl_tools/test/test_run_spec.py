"""RunSpec: the one typed description of a run. It round-trips through the run folder, refuses unknown keys naming
the nearest field, makes `trl train`'s flags from its fields, and an experiment's variants are replaces of it."""
import dataclasses
import pathlib

import pytest
import yaml

from trl_common.typed_params import field_docs, source_field_docs
from trl_tools import cli, experiment, experiment_catalog, launch_plan, run_spec


def _own_config(tmp_path, change):
    data = launch_plan.task_config('maze7').to_mapping()
    change(data)
    path = tmp_path / 'own.yaml'
    path.write_text(yaml.safe_dump(data))
    return str(path)


@pytest.mark.parametrize('task', ['maze7', 'maze40', 'grasp', 'mario'])
def test_a_resolved_spec_written_to_the_run_folder_reads_back_equal(tmp_path, task):
    run = tmp_path / 'run'
    spec = launch_plan.resolve(launch_plan.task_config(task), run, workers=3, envs=2, max_env_steps=5000,
                               until_='task_start', preset='paper')
    launch_plan.write_params(spec, run / 'params.yaml')
    back = launch_plan.read_run_config(run)
    assert back == spec
    assert back.launch.workers == 3 and back.params('policy_node')['a3c'] == dict(
        spec.params('policy_node')['a3c'], workers=3, envs_per_worker=2)


@pytest.mark.parametrize('change,message', [
    (lambda d: d['trl_train'].update(worker=3), "trl_train: unknown parameter 'worker'; did you mean workers?"),
    (lambda d: d['/**/curriculum_node']['ros__parameters'].update(candidate_batches=2),
     "/\\*\\*/curriculum_node: unknown parameter 'candidate_batches'; did you mean candidate_batch?"),
    (lambda d: d['/**/policy_node']['ros__parameters']['a3c'].update(learning_rat=0.1),
     "/\\*\\*/policy_node a3c: unknown parameter 'learning_rat'; did you mean learning_rate?"),
    (lambda d: d.update({'/**/policy_nod': {'ros__parameters': {}}}),
     "node section: unknown parameter 'policy_nod'; did you mean policy_node?"),
    (lambda d: d['trl_train'].update(workers='two'), 'parameter trl_train.workers = .two.: must be int'),
    (lambda d: d['/**/curriculum_node']['ros__parameters'].update(candidate_rollouts_train=False),
     'candidate_rollouts_train is now candidate_learning \\(True -> all, False -> none\\)'),
])
def test_a_key_no_field_knows_is_refused_naming_the_nearest(tmp_path, change, message):
    with pytest.raises(ValueError, match=message):
        launch_plan.task_config(_own_config(tmp_path, change))


def test_the_policy_nodes_workers_are_the_launchers_only(tmp_path):
    """a3c.workers under policy_node was silently overwritten by trl_train.workers: now it is refused."""
    own = _own_config(tmp_path, lambda d: d['/**/policy_node']['ros__parameters']['a3c'].update(workers=4))
    with pytest.raises(ValueError, match=r'a3c.workers: set by the launcher from trl_train.workers \(--workers\)'):
        launch_plan.resolve(launch_plan.task_config(own), tmp_path / 'run')


def test_each_train_flag_is_a_launch_spec_field_with_its_docstring_as_help():
    parser = cli.build_parser()
    train = next(a for a in parser._subparsers._group_actions[0].choices['train']._actions if a.dest == 'workers')
    assert train.help.startswith(field_docs(run_spec.LaunchSpec)['workers'])
    actions = {a.dest: a for a in parser._subparsers._group_actions[0].choices['train']._actions}
    docs = field_docs(run_spec.LaunchSpec)
    for field in run_spec.flag_fields():
        action = actions[field.name]
        assert action.option_strings == [field.metadata['flag']]
        assert action.help.startswith(docs[field.name]), field.name
    args = parser.parse_args(['train', 'maze7', '--budget-steps', '300', '--workers', '3', '--storage', 'mcap'])
    assert (args.max_env_steps, args.workers, args.record_storage, args.variant) == (300, 3, 'mcap', None)
    with pytest.raises(SystemExit):
        parser.parse_args(['train', '--workers', 'two'])


def test_bad_launch_values_name_their_flag():
    spec = launch_plan.task_config('maze7')
    for change, message in ((dict(workers=0), '--workers 0: must be >= 1'),
                            (dict(variant='ppo'), '--variant ppo: one of trl, rcg'),
                            (dict(max_env_steps=-1), '--budget-steps -1: must be an integer >= 0'),
                            (dict(preset='fast'), '--preset fast: one of paper'),
                            (dict(max_minutes=0.0), '--max-minutes 0.0: must be > 0')):
        with pytest.raises(ValueError, match=message):
            launch_plan.resolve(spec.replace(**change), pathlib.Path('/nonexistent/run'))


def test_an_experiments_variant_is_a_replace_of_the_tasks_spec(tmp_path):
    plan = experiment.make_plan('ablation', seeds=1, tasks=['maze7'], budget_steps=20000)
    exp = experiment_catalog.EXPERIMENTS['ablation']
    config = experiment.run_config(plan, 'maze7', exp.variant('rcg'), 0, tmp_path)
    expected = dataclasses.replace(launch_plan.task_config('maze7').launch, variant='rcg', until='task_start',
                                   max_env_steps=20000)
    assert config['trl_train'] == expected.to_mapping()
    assert config['/**/curriculum_node']['ros__parameters']['seed'] == 0


@pytest.mark.parametrize('old,new', [(False, 'none'), (True, 'all')])
def test_a_run_folder_of_before_a_rename_reads_back_with_the_new_name(tmp_path, old, new):
    run = tmp_path / 'run'
    spec = launch_plan.resolve(launch_plan.task_config('maze40'), run)
    launch_plan.write_params(spec, run / 'params.yaml')
    params = yaml.safe_load((run / 'params.yaml').read_text())
    curriculum = params['/**/curriculum_node']['ros__parameters']
    curriculum.pop('candidate_learning', None)
    curriculum['candidate_rollouts_train'] = old
    (run / 'params.yaml').write_text(yaml.safe_dump(params) + '# end of params.yaml\n')
    back = launch_plan.read_run_config(run).params('curriculum_node')
    assert back['candidate_learning'] == new and 'candidate_rollouts_train' not in back


def test_the_envs_per_worker_help_is_the_a3c_fields_docstring_read_without_torch():
    import subprocess
    import sys
    from trl_learning.a3c import A3CConfig
    parser = cli.build_parser()
    train = {a.dest: a for a in parser._subparsers._group_actions[0].choices['train']._actions}
    assert train['envs_per_worker'].help.startswith(field_docs(A3CConfig)['envs_per_worker'])
    probe = 'import sys; from trl_tools import cli; cli.build_parser(); print("torch" in sys.modules)'
    assert subprocess.run([sys.executable, '-c', probe], capture_output=True, text=True).stdout.strip() == 'False'
    with pytest.raises(ValueError, match='no class Nothing'):
        source_field_docs('trl_learning.a3c', 'Nothing')
