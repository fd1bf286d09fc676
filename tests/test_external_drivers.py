"""`trl train --drivers external` with the template driver (trl_driver_template: a base on a grid, its own
joint names, frame and episode counter, nothing of trl_sim): the launcher starts no sim node, waits for the
three drivers the test starts at namespaces of its own choosing (as a robot integrator starts theirs), takes
the goal recorded on a driver (`trl driver record-goal`), and trains to the task start. Bad input: no goal
file, a driver that never appears, a goal of another task."""
import json
import os
import subprocess

import pytest
import yaml

from helpers.ros_proc import REPO, start_process, stop_process
from helpers.train_run import CONFIG, TRL, no_orphans
from trl_common.ros.convert import state_to_msg
from trl_common.ros.driver_client import DriverClient
from trl_common.ros.service_link import ServiceLink
from trl_common.task_types import TaskState
from trl_tools.bags import bag_info

pytestmark = pytest.mark.ros
DRIVER = str(REPO / 'ros2_ws/install/trl_driver_template/lib/trl_driver_template/grid_driver')
NAMESPACES = ('/robot0', '/robot1', '/robot_sim')  # the integrator's names: drivers at /robot0/driver, ...
# a small layout (the goal 4 cells from the start), so that the run reaches the task start in seconds even on a
# loaded machine; the default layout's training is the template's own test
LAYOUT = "layout:=['S..', '.#.', '..G']"


def _config(tmp_path, name, **launcher):
    """The maze5 system test's config, pointed at the template drivers: their namespaces and the task spec of
    robot 0 for the tendency node (the episode counter, elapsed, comes from the drivers' task spec)."""
    data = yaml.safe_load(CONFIG.read_text())
    data['trl_train'].update(launcher)
    data['trl_train']['record_topics'] = ['/trl/curriculum_node/phase_status', '/trl/policy_node/stats']
    del data['/**/sim_node']
    data['/**/policy_node']['ros__parameters'].update(service_timeout_s=5.0, sim_node_format='/robot{worker}/driver',
                                                      eval_every_steps=300)
    data['/**/curriculum_node']['ros__parameters'].update(driver='/robot_sim/driver')
    # no tendency_node task_spec: the launcher points it at lane 0's driver (/robot0/driver/task_spec)
    path = tmp_path / f'{name}.yaml'
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _trl(*args, timeout=480):
    return subprocess.run([TRL, *map(str, args)], capture_output=True, text=True, timeout=timeout)


@pytest.mark.timeout(900)
@pytest.mark.slow
def test_external_drivers_train_to_the_task_start_and_bad_input_is_refused(tmp_path):
    sims = [start_process([DRIVER, '--ros-args', '-p', LAYOUT, '-r', f'__ns:={ns}'], tmp_path / f'driver{i}.log')
            for i, ns in enumerate(NAMESPACES)]
    link = ServiceLink('external_driver_test', timeout_s=30.0)
    try:
        check = _trl('driver', 'check', '/robot0/driver', timeout=120)
        assert check.returncode == 0 and '9 of 9 checks passed' in check.stdout, check.stdout
        curriculum_driver = DriverClient(link, '/robot_sim/driver')
        curriculum_driver.reset()
        goal_cell = TaskState(joint_names=['base_x', 'base_y'], joint_positions=[2.0, 2.0],
                              joint_velocities=[0.0, 0.0], extra_names=['elapsed'], extra_values=[0.0])
        curriculum_driver.set_state(state_to_msg(goal_cell, frame_id='grid'))  # the robot moved to the goal
        goal = tmp_path / 'goal.yaml'
        assert _trl('driver', 'record-goal', '/robot_sim/driver', goal, timeout=60).returncode == 0
        curriculum_driver.reset()

        no_goal = _trl('train', _config(tmp_path, 'no_goal'), '--drivers', 'external', '--runs', tmp_path / 'r0')
        assert no_goal.returncode == 2 and 'the config needs trl_train.goal' in no_goal.stderr

        missing = _trl('train', _config(tmp_path, 'three', goal=str(goal), workers=3), '--drivers', 'external',
                       '--runs', tmp_path / 'r1', timeout=120)
        assert missing.returncode == 2, missing.stdout[-2000:] + missing.stderr[-2000:]
        assert 'no driver after 5 s: /robot2/driver/reset' in missing.stderr
        assert 'waiting for 4 external drivers' in missing.stdout

        other = tmp_path / 'grasp_goal.yaml'
        other.write_text('- name: goal\n  joints: {elbow_joint: 1.0}\n')
        wrong = _trl('train', _config(tmp_path, 'wrong', goal=str(other)), '--drivers', 'external',
                     '--runs', tmp_path / 'r2', timeout=180)
        assert wrong.returncode == 1 and 'the curriculum failed' in wrong.stdout and 'elbow_joint' in wrong.stdout, \
            wrong.stdout[-2000:]

        # the run trains on the drivers to the task start (a budget bounds it should it not), evaluates from
        # their task start and writes its files as with sim nodes
        out = _trl('train', _config(tmp_path, 'external', goal=str(goal)), '--drivers', 'external',
                   '--budget-steps', 20000, '--record', '--runs', tmp_path / 'runs')
        [run] = (tmp_path / 'runs').iterdir()
        assert (run / 'summary.json').is_file(), out.stdout[-3000:] + out.stderr[-2000:]
        summary = json.loads((run / 'summary.json').read_text())
        assert out.returncode == 0 and summary['mastered'], out.stdout[-3000:] + out.stderr[-2000:]
        assert 'all 3 drivers are there' in out.stdout and summary['ended'] == 'the curriculum is done', \
            out.stdout[-3000:]
        logs = sorted(p.name for p in (run / 'logs').iterdir())
        assert not [n for n in logs if n.startswith('sim_')], logs  # the launcher started no sim node
        assert (run / 'goal.yaml').read_text() == goal.read_text()
        assert (run / 'task_start_eval.csv').is_file() and summary['eval_episodes'] == 10
        assert not no_orphans(run)
        counts = {t.name: t.count for t in bag_info(run / 'bag').topics}
        assert counts.get('/trl/curriculum_node/phase_status', 0) >= 2 and counts.get('/trl/policy_node/stats'), \
            counts
        # --resume of the finished run: the same external drivers waited for, no sim node, the end judged again
        resumed = _trl('train', '--resume', run, timeout=300)
        assert resumed.returncode == 0, resumed.stdout[-3000:] + resumed.stderr[-2000:]
        assert '(resumed)' in resumed.stdout and 'all 3 drivers are there' in resumed.stdout, resumed.stdout[-3000:]
        assert not [n for n in (run / 'logs').iterdir() if n.name.startswith('sim_')]
        assert not no_orphans(run)
        for sim in sims:
            assert sim.poll() is None  # the drivers are the integrator's: the launcher leaves them running
    finally:
        link.close()
        for i, sim in enumerate(sims):
            assert stop_process(sim) == 0, (tmp_path / f'driver{i}.log').read_text()[-2000:]
    assert os.environ.get('ROS_DOMAIN_ID')  # conftest's own domain: the /trl names of other runs are not heard
