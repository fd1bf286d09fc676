"""The launcher's plan as data: task configs, the resolved run folder, resume checks (no processes started)."""
import json

import pytest
import yaml

from trl_tools import launch_plan, train


def test_every_shipped_task_config_loads_and_names_its_nodes():
    tasks = launch_plan.known_tasks()
    assert 'maze7' in tasks and 'maze40' in tasks
    for task in tasks:
        cfg = launch_plan.task_config(task)
        assert cfg.name == task or cfg.name.startswith('maze')
        for node in launch_plan.NODE_SECTIONS:
            assert f'/**/{node}' in cfg.sections, (task, node)


def test_an_unknown_task_lists_the_known_ones():
    with pytest.raises(ValueError, match=r"unknown task 'maze7x'; known tasks: .*maze40.*maze7"):
        launch_plan.task_config('maze7x')


def test_resolve_fills_the_run_folder_and_overrides(tmp_path):
    cfg = launch_plan.resolve(launch_plan.task_config('maze7'), tmp_path / 'run', workers=3, variant='rcg',
                              record=True)
    run = str((tmp_path / 'run').resolve())
    assert cfg.params('policy_node')['a3c']['workers'] == 3 and cfg.params('policy_node')['variant'] == 'rcg'
    assert cfg.params('curriculum_node')['goal_file'] == run + '/goal.yaml'
    names = [n.name for n in launch_plan.plan(cfg)]
    assert names == ['sim_worker0', 'sim_worker1', 'sim_worker2', 'sim_curriculum', 'curriculum_node',
                     'recorder', 'policy_node']  # rcg: no tendency node
    with pytest.raises(ValueError, match='--workers 0'):
        launch_plan.resolve(launch_plan.task_config('maze7'), tmp_path / 'r', workers=0)


def test_dry_run_writes_a_run_folder_that_reads_back(tmp_path, capsys):
    assert train.train('maze7', runs_root=str(tmp_path), dry_run=True) == 0
    [run] = list(tmp_path.iterdir())
    out = capsys.readouterr().out
    assert 'lib/trl_sim/sim_node --ros-args -r __ns:=/trl/worker0' in out and '--params-file' in out
    params = yaml.safe_load((run / 'params.yaml').read_text())
    assert 'trl_train' not in params and params['/**/sim_node']['ros__parameters']['task'] == 'maze7'
    goal = yaml.safe_load((run / 'goal.yaml').read_text())
    assert goal[0]['extras']['row'] == 6.0  # the exit of the 7 x 7 maze
    cfg = train.check_resumable(run)
    assert cfg.name == 'maze7' and cfg.launcher['workers'] == 2


def test_resume_names_the_file_that_is_wrong(tmp_path):
    assert train.train('maze7', runs_root=str(tmp_path), dry_run=True) == 0
    [run] = list(tmp_path.iterdir())
    with pytest.raises(ValueError, match='no such run folder'):
        train.check_resumable(tmp_path / 'nope')
    (run / 'policy.pt').write_bytes(b'not a checkpoint')
    with pytest.raises(ValueError, match=r'policy.pt: corrupt'):
        train.check_resumable(run)
    (run / 'policy.pt').unlink()
    (run / 'curriculum.json').write_text('{"format": ')
    with pytest.raises(ValueError, match=r'curriculum.json: corrupt'):
        train.check_resumable(run)
    (run / 'curriculum.json').unlink()
    (run / 'params.yaml').write_text('a: [')
    with pytest.raises(ValueError, match='params.yaml'):
        train.check_resumable(run)
    (run / 'params.yaml').unlink()
    with pytest.raises(ValueError, match=r'params.yaml: missing'):
        train.check_resumable(run)
    with pytest.raises(ValueError, match='keeps its config'):
        (run / 'params.yaml').write_text(yaml.safe_dump({'/**/sim_node': {'ros__parameters': {}}}))
        train.prepare(None, workers=5, resume=str(run))


def test_cli_exit_codes_for_bad_input(tmp_path, capsys):
    from trl_tools.cli import main
    assert main(['train', 'nosuchtask', '--runs', str(tmp_path)]) == 2
    assert 'known tasks' in capsys.readouterr().err
    assert main(['train', '--resume', str(tmp_path / 'missing')]) == 2
    assert 'no such run folder' in capsys.readouterr().err
    assert main(['eval', str(tmp_path / 'missing')]) == 2
    assert 'no such run folder' in capsys.readouterr().err


def test_progress_line_reads_status_and_metrics(tmp_path):
    (tmp_path / 'status.json').write_text(json.dumps({'state': 'training', 'phase_index': 3, 'k': 10,
                                                      'step_size': 4, 'success_rate': 0.5,
                                                      'progress': 0.25}))
    (tmp_path / 'metrics.csv').write_text('wall_time,env_steps,worker,phase_index,start_id,success,steps,'
                                          'task_return,tendency_return,hinted_steps\n'
                                          '1.0,100,0,3,65536,1,10,1,0.01,5\n1.5,120,1,3,65537,0,20,0,0,5\n1.6,1')
    line = train.progress_line(tmp_path, 10.0, 60.0)
    assert 'phase 3 training' in line and 'start-set success 50 %' in line and 'env steps 120' in line
    assert 'last 2 episodes 50 %' in line and 'hint rate 0.33' in line  # the torn last row is skipped
    assert 'ETA ~0.5 min (25 % of the way)' in line  # 10 s for a quarter: 30 s to go


def test_the_launch_file_for_full_installs_is_installed_and_starts_the_same_nodes():
    import ast
    path = launch_plan.config_dir().parent / 'launch' / 'trl_train.launch.py'
    assert path.is_file(), path  # installed next to the configs (share/trl_tools/launch)
    source = path.read_text()
    tree = ast.parse(source)
    assert 'generate_launch_description' in {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    for executable in ('sim_node', 'tendency_node', 'curriculum_node', 'policy_node'):
        assert f"executable='{executable}'" in source
    for namespace in ("f'/trl/worker{w}'", "'/trl/curriculum'", "'/trl'"):
        assert namespace in source
