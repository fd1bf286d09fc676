"""The launcher's plan as data: task configs, the resolved run folder, resume checks (no processes started)."""
import dataclasses
import json
import pathlib
import shutil

import pytest
import yaml

from trl_tools import launch_plan, run_end, run_spec, train


# The task's facts, declared once by the task and read by the nodes from the driver's ~/task_spec: no shipped
# config repeats them.
TASK_FACTS = {'num_actions', 'max_episode_steps', 'observation_encoding', 'obs_shape', 'encoding', 'maze_codes'}


def _keys(tree):
    for key, value in tree.items():
        yield key
        if isinstance(value, dict):
            yield from _keys(value)


def test_every_shipped_task_config_loads_names_its_nodes_and_repeats_no_task_fact():
    tasks = launch_plan.known_tasks()
    assert 'maze7' in tasks and 'maze40' in tasks
    for task in tasks:
        cfg = launch_plan.task_config(task)
        assert cfg.name == task or cfg.name.startswith('maze')
        for node in ('sim_node', 'curriculum_node', 'policy_node'):
            assert f'/**/{node}' in cfg.sections, (task, node)
        repeated = TASK_FACTS & set(_keys(cfg.sections))
        assert not repeated, f'{task}: {sorted(repeated)} belong to the task spec'


def test_an_unknown_task_lists_the_known_ones():
    with pytest.raises(ValueError, match=r"unknown task 'maze7x'; known tasks: .*maze40.*maze7"):
        launch_plan.task_config('maze7x')


def test_resolve_fills_the_run_folder_and_overrides(tmp_path):
    cfg = launch_plan.resolve(launch_plan.task_config('maze7'), tmp_path / 'run', workers=3, variant='rcg',
                              record=True)
    run = str((tmp_path / 'run').resolve())
    assert cfg.params('policy_node')['a3c']['workers'] == 3 and cfg.params('policy_node')['variant'] == 'rcg'
    # params.yaml: relative to the run folder; the session's params file: absolute, where the folder is now
    assert cfg.params('curriculum_node')['goal_file'] == 'goal.yaml' and cfg.params('policy_node')['run_dir'] == '.'
    session = launch_plan.session_config(cfg, tmp_path / 'run')
    assert session.params('curriculum_node')['goal_file'] == run + '/goal.yaml'
    assert session.params('policy_node')['run_dir'] == session.params('curriculum_node')['run_dir'] == run
    names = [n.name for n in launch_plan.plan(cfg)]
    assert names == ['sim_worker0', 'sim_worker1', 'sim_worker2', 'sim_curriculum', 'curriculum_node',
                     'recorder', 'policy_node']  # rcg: no tendency node
    with pytest.raises(ValueError, match='--workers 0'):
        launch_plan.resolve(launch_plan.task_config('maze7'), tmp_path / 'r', workers=0)


def test_envs_per_worker_gives_each_worker_sim_node_that_many_environments(tmp_path, capsys):
    """The policy node's a3c.envs_per_worker E (config or --envs-per-worker): every worker's sim node gets
    -p envs:=E (its lanes' environments), the curriculum's keeps one; E = 1 starts the nodes as before."""
    def sims(cfg):
        return {n.name: n.extra for n in launch_plan.plan(cfg) if n.executable == 'sim_node'}
    quiet = ['-p', 'clock:=false', '-p', 'tf:=false']  # one /clock and TF tree per graph: worker 0's
    assert sims(launch_plan.resolve(launch_plan.task_config('maze7'), tmp_path / 'a')) == {
        'sim_worker0': [], 'sim_worker1': quiet, 'sim_curriculum': quiet}
    cfg = launch_plan.resolve(launch_plan.task_config('maze7'), tmp_path / 'b', workers=2, envs=3)
    assert cfg.params('policy_node')['a3c']['envs_per_worker'] == 3
    assert sims(cfg) == {'sim_worker0': ['-p', 'envs:=3'], 'sim_worker1': ['-p', 'envs:=3'] + quiet,
                         'sim_curriculum': quiet}
    own = launch_plan.task_config('maze7')
    own.params('policy_node').setdefault('a3c', {})['envs_per_worker'] = 2  # set in a config of one's own
    assert sims(launch_plan.resolve(own, tmp_path / 'c'))['sim_worker1'] == ['-p', 'envs:=2'] + quiet
    with pytest.raises(ValueError, match='--envs-per-worker 0: must be >= 1'):
        launch_plan.resolve(launch_plan.task_config('maze7'), tmp_path / 'd', envs=0)
    own.params('policy_node')['a3c']['envs_per_worker'] = 0
    with pytest.raises(ValueError, match=r'a3c.envs_per_worker = 0 \(policy_node\): must be an integer >= 1'):
        launch_plan.resolve(own, tmp_path / 'e')
    own.params('policy_node')['a3c']['envs_per_worker'] = 2
    own.params('sim_node')['envs'] = 2
    with pytest.raises(ValueError, match='/sim_node: envs is set by the launcher'):
        launch_plan.resolve(own, tmp_path / 'f')
    assert train.train('maze7', runs_root=str(tmp_path / 'runs'), dry_run=True, envs=2) == 0
    out = capsys.readouterr().out
    assert '__ns:=/trl/worker1 --params-file' in out and out.count('-p envs:=2') == 2
    [run] = list((tmp_path / 'runs').iterdir())
    assert launch_plan.envs_per_worker(train.check_resumable(run)) == 2  # a resume starts the same suite
    with pytest.raises(ValueError, match='--envs-per-worker 3: the run was made with 2'):
        train.prepare(None, envs=3, resume=str(run))
    from trl_tools.cli import build_parser
    assert build_parser().parse_args(['train', 'maze7', '--envs-per-worker', '4']).envs_per_worker == 4


def test_the_paper_preset_brings_alg_2_back_over_a_configs_options_and_a_resume_keeps_it(tmp_path, capsys):
    """--preset paper over a config that chose other options (self-avoiding walks, capped SuccessRate episodes,
    relative Eq. 4): the curriculum gets the paper's rule, launcher.yaml remembers the preset, and a resume with
    another one is refused; an unknown preset lists the presets."""
    data = yaml.safe_load((launch_plan.config_dir() / 'maze40.yaml').read_text())
    options = dict(walk_rule='self_avoiding', candidate_max_steps=400, eq4_scaling='relative', extension_walk='carry',
                   candidate_batch=2, walk_adaptation='share', candidate_stop='decided', candidate_learning='gains',
                   candidate_lanes=4, phase_max_steps=400, previous_phase_replay=0.5)
    data['/**/curriculum_node']['ros__parameters'].update(options)
    config = tmp_path / 'maze40-options.yaml'
    config.write_text(yaml.safe_dump(data))
    chosen = launch_plan.resolve(launch_plan.task_config(str(config)), tmp_path / 'a').params('curriculum_node')
    assert (chosen['walk_rule'], chosen['candidate_max_steps']) == ('self_avoiding', 400)
    cfg = launch_plan.resolve(launch_plan.task_config(str(config)), tmp_path / 'b', preset='paper')
    curriculum = cfg.params('curriculum_node')
    assert [curriculum[k] for k in options] == ['uniform', 0, 'paper', 'restart', 1, 'run', 'full', 'all', 0, 0, 0.0]
    from trl_learning.curriculum_config import CurriculumNodeConfig
    from trl_learning.trl_config import TRLConfig
    defaults = {**dataclasses.asdict(TRLConfig()), **dataclasses.asdict(CurriculumNodeConfig())}
    assert {k: defaults[k] for k in options} == {k: curriculum[k] for k in options}  # the paper's = the defaults
    assert set(run_spec.PRESETS['paper']['curriculum_node']) == set(options)  # and the test checks every one
    assert cfg.launch.preset == 'paper'
    for name in ('maze7', 'grasp', 'mario'):  # it fits every task
        launch_plan.resolve(launch_plan.task_config(name), tmp_path / name, preset='paper')
    with pytest.raises(ValueError, match='--preset fast: one of paper'):
        launch_plan.resolve(launch_plan.task_config('maze7'), tmp_path / 'c', preset='fast')
    assert train.train('maze7', runs_root=str(tmp_path / 'runs'), dry_run=True, preset='paper') == 0
    [run] = list((tmp_path / 'runs').iterdir())
    assert launch_plan.read_run_config(run).launch.preset == 'paper'
    assert train.train(None, resume=str(run), dry_run=True, preset='other') == 2
    assert '--preset other: the run was made with paper' in capsys.readouterr().err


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
    assert cfg.name == 'maze7' and cfg.launch.workers == 2


def _dry_run(root, task='maze7'):
    assert train.train(task, runs_root=str(root), dry_run=True) == 0
    [run] = list(pathlib.Path(root).iterdir())
    return run


def _fake_checkpoints(run):
    """What a run has after training: the files a resume reads, valid."""
    from trl_learning.a3c import A3C, A3CConfig
    from trl_learning.checkpoint import atomic_json_save, atomic_torch_save, save_checkpoint
    from trl_learning.training_stats import CSV_FIELDS
    save_checkpoint(run / 'policy.pt', A3C(A3CConfig(workers=1, network='maze'), (5, 9, 9), 4))
    atomic_torch_save({'trained_phase': 1}, run / 'tendency.pt')
    atomic_json_save({'format': 'trl-curriculum-resume/1', 'status': 'training'}, run / 'curriculum.json')
    (run / 'metrics.csv').write_text(','.join(CSV_FIELDS) + '\n1.0,100,0,1,65536,1,10,1,0.01,5\n1.5,1')


def test_resume_names_the_file_that_is_wrong(tmp_path):
    run = _dry_run(tmp_path)
    _fake_checkpoints(run)
    train.check_resumable(run)  # a torn last row of metrics.csv is normal (a killed node): readers skip it
    with pytest.raises(ValueError, match='no such run folder'):
        train.check_resumable(tmp_path / 'nope')
    originals = {name: (run / name).read_bytes() for name in ('params.yaml', 'launcher.yaml', 'goal.yaml',
                                                              'policy.pt', 'tendency.pt', 'curriculum.json',
                                                              'metrics.csv')}
    params = originals['params.yaml']
    broken = {
        'params.yaml': [params[:len(params) // 2], params[:-1], params[:-20], b'a: [', b'', params + b'x: [',
                        params.replace(b'goal_file: goal.yaml', b'goal_file:')],
        'launcher.yaml': [originals['launcher.yaml'][:-3], b'trl_train: 3\n'],
        'goal.yaml': [b'- name: goal\n  extras: {row: x', b'[]', b'- name: goal\n  extras: {nope: 1}\n'],
        'policy.pt': [originals['policy.pt'][:100], b'not a checkpoint'],
        'tendency.pt': [originals['tendency.pt'][:50]],
        'curriculum.json': [b'{"format": ', b'[1, 2]'],
        'metrics.csv': [b'\x00\x00\x00', b'wall_time,env_st'],
    }
    for name, contents in broken.items():
        for content in contents:
            (run / name).write_bytes(content)
            with pytest.raises(ValueError) as info:
                train.check_resumable(run)
            message = str(info.value)
            assert message.startswith(str(run / name) + ': '), (name, content[-40:], message)
            assert '\n' not in message, message  # one line
            (run / name).write_bytes(originals[name])
        train.check_resumable(run)
    for name in ('params.yaml', 'launcher.yaml', 'goal.yaml'):
        (run / name).unlink()
        with pytest.raises(ValueError, match=f'{name}: missing'):
            train.check_resumable(run)
        (run / name).write_bytes(originals[name])
    with pytest.raises(ValueError, match='keeps its config'):
        train.prepare(None, workers=5, resume=str(run))


def test_resume_checks_the_keyframes_file(tmp_path):
    run = _dry_run(tmp_path, 'maze100')  # a task with shipped keyframes
    assert yaml.safe_load((run / 'params.yaml').read_text())['/**/curriculum_node']['ros__parameters'][
        'keyframes_file'] == 'keyframes.yaml'
    train.check_resumable(run)
    (run / 'keyframes.yaml').write_text('- name: k0\n  extras: {row: [1, 2]}\n')
    with pytest.raises(ValueError, match=r'keyframes.yaml: corrupt'):
        train.check_resumable(run)
    (run / 'keyframes.yaml').unlink()
    with pytest.raises(ValueError, match=r'keyframes.yaml: missing'):
        train.check_resumable(run)


def test_a_truncated_params_file_is_named_in_one_line_and_exits_2(tmp_path, capsys):
    from trl_tools.cli import main
    run = _dry_run(tmp_path)
    capsys.readouterr()
    text = (run / 'params.yaml').read_bytes()
    (run / 'params.yaml').write_bytes(text[:-30])
    before = sorted((p.name, p.stat().st_mtime_ns) for p in run.iterdir())
    assert main(['train', '--resume', str(run)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f'trl train: {run / "params.yaml"}: truncated (its last line, \'# end of params.yaml\', is missing)'
    assert sorted((p.name, p.stat().st_mtime_ns) for p in run.iterdir()) == before  # nothing was written


def _listing(folder):
    return sorted((str(p.relative_to(folder)), p.stat().st_size, p.stat().st_mtime_ns)
                  for p in pathlib.Path(folder).rglob('*'))


def test_a_copied_run_resumes_in_its_new_place_and_leaves_the_old_one_alone(tmp_path, capsys):
    old = _dry_run(tmp_path / 'a')
    _fake_checkpoints(old)
    params = yaml.safe_load((old / 'params.yaml').read_text())
    for node, keys in launch_plan.RUN_PATHS.items():  # nothing in params.yaml names the folder itself
        for key in keys:
            value = params[f'/**/{node}']['ros__parameters'].get(key)
            assert value is None or not pathlib.Path(value).is_absolute(), (node, key, value)
    new = tmp_path / 'b' / 'moved-run'
    shutil.copytree(old, new)
    before = _listing(old)
    capsys.readouterr()
    assert train.train(None, resume=str(new), dry_run=True) == 0  # validates, writes the session file, prints
    out = capsys.readouterr().out
    session = new.resolve() / launch_plan.SESSION_PARAMS
    assert out.count(f'--params-file {session}') == 6 and str(old) not in out
    nodes = yaml.safe_load(session.read_text())
    assert nodes['/**/policy_node']['ros__parameters']['run_dir'] == str(new.resolve())
    assert nodes['/**/tendency_node']['ros__parameters']['run_dir'] == str(new.resolve())
    curriculum = nodes['/**/curriculum_node']['ros__parameters']
    assert curriculum['run_dir'] == str(new.resolve()) and curriculum['goal_file'] == str(new.resolve() / 'goal.yaml')
    assert str(old) not in session.read_text()
    assert _listing(old) == before  # the old folder: not one file written, touched or added


def test_a_run_made_before_run_folders_were_relocatable_resumes_in_its_new_place(tmp_path):
    old = _dry_run(tmp_path / 'a')
    params = yaml.safe_load((old / 'params.yaml').read_text())
    base = str(old.resolve())  # what params.yaml held then: absolute paths into the folder it was made in
    params['/**/policy_node']['ros__parameters']['run_dir'] = base
    params['/**/tendency_node']['ros__parameters']['run_dir'] = base
    params['/**/curriculum_node']['ros__parameters'].update(run_dir=base, goal_file=base + '/goal.yaml')
    (old / 'params.yaml').write_text(yaml.safe_dump(params, sort_keys=False))
    launcher = (old / 'launcher.yaml').read_text().splitlines()
    (old / 'launcher.yaml').write_text('\n'.join(launcher[1:-1]) + '\n')  # no header and end line either
    new = tmp_path / 'b'
    shutil.copytree(old, new)
    cfg = train.check_resumable(new)
    session = launch_plan.session_config(cfg, new)
    assert session.params('curriculum_node')['goal_file'] == str(new.resolve() / 'goal.yaml')
    assert session.params('policy_node')['run_dir'] == str(new.resolve())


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
    line = run_end.progress_line(tmp_path, 10.0, 60.0)
    assert 'phase 3 training' in line and 'start-set success 50 %' in line and 'env steps 120' in line
    assert 'last 2 episodes 50 %' in line and 'hint rate 0.33' in line  # the torn last row is skipped
    assert 'ETA ~0.5 min (25 % of the way)' in line  # 10 s for a quarter: 30 s to go
    assert '(12/s)' in line  # no window given: the average since the start, 120 steps in 10 s
    (tmp_path / 'status.json').write_text(json.dumps({'state': 'extending', 'progress': 0.01}))
    assert 'ETA' not in run_end.progress_line(tmp_path, 10.0, 60.0)  # it cannot be estimated yet: left out
    message = 'extending P_3: 7 candidates measured, the last SuccessRate 1.00'
    (tmp_path / 'status.json').write_text(json.dumps({'state': 'extending', 'message': message}))
    assert f'| {message} |' in run_end.progress_line(tmp_path, 10.0, 60.0)  # how far Alg. 2 has got
    (tmp_path / 'status.json').write_text(json.dumps({'state': 'training', 'message': message}))
    assert message not in run_end.progress_line(tmp_path, 10.0, 60.0)


def test_the_progress_rate_is_the_recent_one():
    recent = run_end.RecentRate(window_s=20.0)
    assert recent.rate(0.0, 0) == 0.0
    assert recent.rate(10.0, 1000) == 100.0
    assert recent.rate(20.0, 2000) == 100.0
    assert recent.rate(30.0, 2100) == 55.0  # the window's oldest point is 10.0: 1,100 steps in 20 s
    assert recent.rate(60.0, 2400) == 10.0  # slowed down: 300 steps in the last 30 s, not 40/s since the start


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
    # the same options as trl train: --drivers external (no sim node), --variant plain_a3c (no curriculum)
    assert "DeclareLaunchArgument('drivers'" in source and "== 'external'" in source
    assert "curriculum = variant not in ('plain_a3c', 'data_efficient', 'pbrs_demo', 'curiosity')" in source
    assert tuple(launch_plan.NO_CURRICULUM) == ('plain_a3c', 'data_efficient', 'pbrs_demo', 'curiosity')
    assert "policy['a3c.curiosity'] = True" in source
    assert "policy['curriculum'] = ''" in source and "policy['baseline'] = variant" in source
    assert "quiet = {'clock': False, 'tf': False}" in source  # one /clock and TF tree, as the plan


def test_a_supervisor_given_a_runs_params_yaml_hands_the_nodes_absolute_paths(tmp_path):
    """What bench/bench_node_suite.py does: Supervisor(run, run / 'params.yaml'); the nodes must not get '.'."""
    from trl_tools.supervisor import Supervisor
    run = _dry_run(tmp_path)
    (run / launch_plan.SESSION_PARAMS).unlink()
    sup = Supervisor(run, run / 'params.yaml')
    assert sup.params_file == run.resolve() / launch_plan.SESSION_PARAMS
    nodes = yaml.safe_load(sup.params_file.read_text())
    assert nodes['/**/policy_node']['ros__parameters']['run_dir'] == str(run.resolve())


def test_plain_a3c_starts_no_curriculum_and_a_budget_and_until_reach_the_policy_node(tmp_path):
    """--variant plain_a3c: only the sim nodes and the policy node, whose episodes all start at the task start
    (curriculum ''); --budget-steps is the policy node's max_env_steps; plain_a3c always ends on the task-start
    curve. A resumed run keeps both, and bad values are refused naming the flag."""
    cfg = launch_plan.resolve(launch_plan.task_config('maze7'), tmp_path / 'r', variant='plain_a3c',
                              max_env_steps=5000)
    assert [n.name for n in launch_plan.plan(cfg)] == ['sim_worker0', 'sim_worker1', 'policy_node']
    policy = cfg.params('policy_node')
    assert policy['curriculum'] == '' and policy['variant'] == 'plain' and policy['max_env_steps'] == 5000
    assert launch_plan.until(cfg) == 'task_start' and not launch_plan.uses_curriculum(cfg)
    trl = launch_plan.resolve(launch_plan.task_config('maze7'), tmp_path / 'r2', until_='task_start')
    assert launch_plan.until(trl) == 'task_start' and trl.params('policy_node')['max_env_steps'] == 0
    assert 'curriculum' not in trl.params('policy_node')  # the default: the curriculum node
    assert launch_plan.until(launch_plan.resolve(launch_plan.task_config('maze7'), tmp_path / 'r3')) == 'curriculum'
    for kw, message in (({'max_env_steps': -1}, '--budget-steps -1'), ({'until_': 'never'}, '--until never'),
                        ({'variant': 'a3c'}, '--variant a3c: one of trl, rcg, plain, plain_a3c, data_efficient')):
        with pytest.raises(ValueError, match=message):
            launch_plan.resolve(launch_plan.task_config('maze7'), tmp_path / 'bad', **kw)

    assert train.train('maze7', runs_root=str(tmp_path / 'runs'), dry_run=True, variant='plain_a3c',
                       budget_steps=3000) == 0
    [run] = (tmp_path / 'runs').iterdir()
    saved = launch_plan.read_run_config(run)  # no curriculum section needed to read it back
    assert saved.launch.variant == 'plain_a3c' and saved.launch.max_env_steps == 3000
    with pytest.raises(ValueError, match='--budget-steps 10: the run was made with 3000'):
        train.prepare(None, budget_steps=10, resume=str(run))
    with pytest.raises(ValueError, match='--until curriculum: the run was made with task_start'):
        train.prepare(None, until='curriculum', resume=str(run))


def test_record_storage_reaches_the_recorder_and_bad_storage_is_refused(tmp_path, capsys):
    cfg = launch_plan.resolve(launch_plan.task_config('maze7'), tmp_path / 'a', record=True, storage='mcap')
    [recorder] = [n for n in launch_plan.plan(cfg) if n.executable == 'recorder']
    assert recorder.extra[-2:] == ['-p', 'storage:=mcap'] and cfg.launch.record_storage == 'mcap'
    plain = launch_plan.resolve(launch_plan.task_config('maze7'), tmp_path / 'b', record=True)
    assert [n for n in launch_plan.plan(plain) if n.executable == 'recorder'][0].extra[-1] == 'storage:=sqlite3'
    with pytest.raises(ValueError, match='--storage mcap: only with --record'):
        launch_plan.resolve(launch_plan.task_config('maze7'), tmp_path / 'c', storage='mcap')
    own = launch_plan.task_config('maze7')
    own.launch.record_storage = 'zip'  # trl_train.record_storage of a config of one's own
    with pytest.raises(ValueError, match='--storage zip: one of sqlite3, mcap'):
        launch_plan.resolve(own, tmp_path / 'd', record=True)
    assert train.train('maze7', runs_root=str(tmp_path / 'runs'), dry_run=True, record=True, storage='mcap') == 0
    assert '-p storage:=mcap' in capsys.readouterr().out


def _demonstration(tmp_path):
    from trl_common.state_files import save_states
    from trl_sim.maze import demonstration
    from trl_tools.train import _make_task
    return save_states(tmp_path / 'demo.yaml', demonstration(_make_task(launch_plan.task_config('maze7'))))


@pytest.mark.parametrize('variant', ['data_efficient', 'pbrs_demo'])
def test_the_demonstration_baselines_start_no_curriculum_and_get_their_demonstration(tmp_path, variant):
    """The spy of the launcher: a baseline of Fig. 6 starts the sim nodes and the policy node only (no
    curriculum, no tendency node: no hints, no phases), its policy node gets variant plain, no curriculum, the
    baseline and the run folder's demonstration; a resume keeps it. A baseline without a demonstration, or a
    demonstration for a variant that uses none, is refused naming the flag."""
    demo = _demonstration(tmp_path)
    assert train.train('maze7', runs_root=str(tmp_path / 'runs'), dry_run=True, variant=variant,
                       demonstrations=[str(demo)], budget_steps=3000) == 0
    [run] = (tmp_path / 'runs').iterdir()
    cfg = launch_plan.read_run_config(run)
    assert [n.name for n in launch_plan.plan(cfg)] == ['sim_worker0', 'sim_worker1', 'policy_node']
    policy = cfg.params('policy_node')
    assert policy['variant'] == 'plain' and policy['curriculum'] == '' and policy['baseline'] == variant
    assert policy['demonstration_dir'] == 'demonstrations' and launch_plan.until(cfg) == 'task_start'
    from trl_learning.policy_config import PolicyNodeConfig
    config = PolicyNodeConfig(**{k: v for k, v in policy.items() if k != 'a3c'}).validate()
    assert config.endpoints().tendency == '' and config.endpoints().curriculum == ''
    session = launch_plan.session_config(cfg, run).params('policy_node')
    assert session['demonstration_dir'] == str((run / 'demonstrations').resolve())
    assert (run / 'demonstrations' / '0.yaml').read_text().count('- name:') == demo.read_text().count('- name:')
    with pytest.raises(ValueError, match=f'--variant {variant}: needs a demonstration'):
        launch_plan.resolve(launch_plan.task_config('maze7'), tmp_path / 'bad', variant=variant)
    with pytest.raises(ValueError, match='trl_train.demonstrations: --variant trl uses none'):
        launch_plan.resolve(launch_plan.task_config('maze7'), tmp_path / 'bad', demonstrations=[str(demo)])
    with pytest.raises(ValueError, match='--demonstrations'):
        train.prepare(None, demonstrations=['other.yaml'], resume=str(run))
    import os  # the same file, named relative to here: the resume takes it
    assert train.prepare(None, demonstrations=[os.path.relpath(demo)], resume=str(run))[0] == run
    (tmp_path / 'broken.yaml').write_text('- name: x\n  extras: {height: 3}\n')
    with pytest.raises(ValueError, match="broken.yaml: demonstration state 0: unknown extra"):
        train.prepare('maze7', variant=variant, demonstrations=[str(tmp_path / 'broken.yaml')],
                      run_dir=str(tmp_path / 'r2'))


def test_curiosity_is_a3c_from_the_task_start_with_icm_and_no_curriculum(tmp_path):
    """--variant curiosity (Table 2's baseline): sim nodes and the policy node only, every episode from the task
    start, the policy node's a3c.curiosity on (trl_learning.curiosity); no demonstration is needed."""
    cfg = launch_plan.resolve(launch_plan.task_config('maze7'), tmp_path / 'r', variant='curiosity')
    assert [n.name for n in launch_plan.plan(cfg)] == ['sim_worker0', 'sim_worker1', 'policy_node']
    policy = cfg.params('policy_node')
    assert policy['a3c']['curiosity'] is True and policy['curriculum'] == '' and policy['variant'] == 'plain'
    assert 'baseline' not in policy and launch_plan.until(cfg) == 'task_start'
    trl = launch_plan.resolve(launch_plan.task_config('maze7'), tmp_path / 'r2')
    assert 'curiosity' not in trl.params('policy_node').get('a3c', {})


def test_an_evaluation_on_another_task_runs_its_sim_node_and_measures_that_levels_completion():
    from trl_sim.mario import LEVEL_END_X, TILE
    from trl_tools.run_end import eval_file
    from trl_tools.train import other_task_overrides
    sim, policy = other_task_overrides('mario1-3')
    assert sim == ['-p', 'task:=mario1-3'] and eval_file('mario1-3') == 'eval-mario1-3.json'
    assert policy == ['-p', 'progress_extra:=x', '-p', 'progress_from:=2.5', '-p',
                      f'progress_to:={LEVEL_END_X["1-3"] / TILE!r}', '-p', 'eval_file:=eval-mario1-3.json']
    assert other_task_overrides('maze11')[1][:2] == ['-p', "progress_extra:=''"]  # a maze measures no progress
    with pytest.raises(ValueError, match='level 1-4: its length is not measured'):
        other_task_overrides('mario1-4')
    with pytest.raises(ValueError, match="unknown task 'maze'; known tasks: "):
        other_task_overrides('maze')


def test_the_shipped_mario_config_measures_1_1_over_its_span():
    from trl_sim.mario import progress_span
    policy = launch_plan.task_config('mario').params('policy_node')
    assert (policy['progress_from'], policy['progress_to']) == progress_span('1-1')


def test_an_evaluation_on_another_task_is_refused_for_a_run_on_external_drivers(tmp_path, capsys):
    run = tmp_path / 'run'
    cfg = launch_plan.resolve(launch_plan.task_config('maze7'), run)
    cfg.launch.drivers = 'external'
    launch_plan.write_params(cfg, run / 'params.yaml')
    (run / 'policy.pt').write_bytes(b'x')
    assert train.evaluate(str(run), None, 'maze11') == 2
    assert '--task maze11: the run trained on external drivers' in capsys.readouterr().err
    cfg.launch.drivers = 'sim'
    launch_plan.write_params(cfg, run / 'params.yaml')
    assert train.evaluate(str(run), None, 'mario1-4') == 2  # refused before any node starts
    assert 'level 1-4: its length is not measured' in capsys.readouterr().err


def test_the_tendency_node_reads_the_task_spec_of_lane_0s_driver_wherever_the_config_puts_the_drivers(tmp_path):
    """Not set by hand: from the policy node's sim_node_format (sim nodes: worker 0's; robots: their driver's);
    a value the config sets stands; no tendency node, no task_spec."""
    sim = launch_plan.resolve(launch_plan.task_config('maze7'), tmp_path / 'a')
    assert sim.params('tendency_node')['task_spec'] == '/trl/worker0/sim_node/task_spec'
    robots = launch_plan.task_config('maze7')
    robots.params('policy_node')['sim_node_format'] = '/robot{worker}/driver'
    robots.launch.goal, robots.launch.drivers = 'goal.yaml', 'external'
    assert launch_plan.resolve(robots, tmp_path / 'b').params('tendency_node')['task_spec'] == \
        '/robot0/driver/task_spec'
    robots.params('tendency_node')['task_spec'] = '/elsewhere/task_spec'
    assert launch_plan.resolve(robots, tmp_path / 'c').params('tendency_node')['task_spec'] == '/elsewhere/task_spec'
    rcg = launch_plan.resolve(launch_plan.task_config('maze7'), tmp_path / 'd', variant='rcg')
    assert 'task_spec' not in rcg.params('tendency_node')
