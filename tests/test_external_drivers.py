"""`trl train --drivers external`: the launcher starts no sim node, waits for drivers already serving at the
configured namespaces (here three sim nodes the test starts, as a robot integrator starts their drivers), takes
the goal recorded on the driver (`trl driver record-goal`), and trains to the task start as with its own sim
nodes. Bad input: no goal file, a driver that never appears, a goal of another task."""
import json
import os
import subprocess

import pytest
import yaml

from helpers.ros_proc import REPO, start_process, stop_process
from helpers.train_run import CONFIG, TRL, no_orphans
from trl_common.ros.driver_client import DriverClient
from trl_common.ros.service_link import ServiceLink
from trl_common.task_types import TaskState
from trl_common.ros.convert import state_to_msg

pytestmark = pytest.mark.ros
SIM = str(REPO / 'ros2_ws/install/trl_sim/lib/trl_sim/sim_node')
NAMESPACES = ('/trl/worker0', '/trl/worker1', '/trl/curriculum')


def _config(tmp_path, name, **launcher):
    data = yaml.safe_load(CONFIG.read_text())
    data['trl_train'].update(launcher)
    data['/**/policy_node']['ros__parameters']['service_timeout_s'] = 5.0
    path = tmp_path / f'{name}.yaml'
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _trl(*args, timeout=480):
    return subprocess.run([TRL, *map(str, args)], capture_output=True, text=True, timeout=timeout)


@pytest.mark.timeout(900)
def test_external_drivers_train_to_the_task_start_and_bad_input_is_refused(tmp_path):
    task = ['-p', 'task:=maze5', '-p', 'seed:=0', '-p', 'max_steps:=60']
    sims = [start_process([SIM, '--ros-args', *task, '-r', f'__ns:={ns}'], tmp_path / f'sim{i}.log')
            for i, ns in enumerate(NAMESPACES)]
    link = ServiceLink('external_driver_test', timeout_s=30.0)
    try:
        curriculum_driver = DriverClient(link, '/trl/curriculum/sim_node')
        curriculum_driver.reset()
        exit_cell = TaskState(extra_names=['row', 'col', 'steps'], extra_values=[4.0, 2.0, 0.0])  # maze5's exit
        curriculum_driver.set_state(state_to_msg(exit_cell))
        goal = tmp_path / 'goal.yaml'
        assert _trl('driver', 'record-goal', '/trl/curriculum/sim_node', goal, timeout=60).returncode == 0
        curriculum_driver.reset()

        no_goal = _trl('train', _config(tmp_path, 'no_goal'), '--drivers', 'external', '--runs', tmp_path / 'r0')
        assert no_goal.returncode == 2 and 'the config needs trl_train.goal' in no_goal.stderr

        missing = _trl('train', _config(tmp_path, 'three', goal=str(goal), workers=3), '--drivers', 'external',
                       '--runs', tmp_path / 'r1', timeout=120)
        assert missing.returncode == 2, missing.stdout[-2000:] + missing.stderr[-2000:]
        assert 'no driver after 5 s: /trl/worker2/sim_node/reset' in missing.stderr
        assert 'waiting for 4 external drivers' in missing.stdout

        other = tmp_path / 'grasp_goal.yaml'
        other.write_text('- name: goal\n  joints: {elbow_joint: 1.0}\n')
        wrong = _trl('train', _config(tmp_path, 'wrong', goal=str(other)), '--drivers', 'external',
                     '--runs', tmp_path / 'r2', timeout=180)
        assert wrong.returncode == 1 and 'the curriculum failed' in wrong.stdout and 'elbow_joint' in wrong.stdout, \
            wrong.stdout[-2000:]

        out = _trl('train', _config(tmp_path, 'external', goal=str(goal)), '--drivers', 'external',
                   '--runs', tmp_path / 'runs')
        [run] = (tmp_path / 'runs').iterdir()
        summary = json.loads((run / 'summary.json').read_text())
        assert out.returncode == (0 if summary['mastered'] else 1), out.stdout[-3000:] + out.stderr[-2000:]
        assert 'all 3 drivers are there' in out.stdout and 'the curriculum is done' in out.stdout
        logs = sorted(p.name for p in (run / 'logs').iterdir())
        assert not [n for n in logs if n.startswith('sim_')], logs  # the launcher started no sim node
        assert (run / 'goal.yaml').read_text() == goal.read_text()
        assert (run / 'task_start_eval.csv').is_file() and summary['eval_episodes'] == 10
        assert not no_orphans(run)
        for sim in sims:
            assert sim.poll() is None  # the drivers are the integrator's: the launcher leaves them running
    finally:
        link.close()
        for i, sim in enumerate(sims):
            assert stop_process(sim) == 0, (tmp_path / f'sim{i}.log').read_text()[-2000:]
    assert os.environ.get('ROS_DOMAIN_ID')  # conftest's own domain: the /trl names of other runs are not heard
