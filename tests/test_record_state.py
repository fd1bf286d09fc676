"""`trl driver record-goal` / `record-keyframe` against a real sim node: the driver's current state saved in the
goal / keyframe file format, read back equal; keyframes appended in order; a driver that is not there is one
line and exit 1."""
import os
import subprocess

import pytest

from helpers.ros_proc import REPO, start_process, stop_process
from helpers.train_run import TRL
from trl_common.ros.convert import state_from_msg
from trl_common.ros.driver_client import DriverClient
from trl_common.ros.service_link import ServiceLink
from trl_common.state_files import load_states

pytestmark = pytest.mark.ros
SIM = str(REPO / 'ros2_ws/install/trl_sim/lib/trl_sim/sim_node')


def _trl(*args):
    return subprocess.run([TRL, *map(str, args)], capture_output=True, text=True, timeout=60)


def test_the_goal_and_keyframes_are_recorded_from_the_drivers_state(tmp_path):
    ns = f'/rec{os.getpid()}'
    driver_ns = f'{ns}/sim_node'
    sim = start_process([SIM, '--ros-args', '-p', 'task:=maze7', '-p', 'seed:=3', '-r', f'__ns:={ns}'],
                        tmp_path / 'sim.log')
    link = ServiceLink('record_state_test', timeout_s=30.0)
    try:
        driver = DriverClient(link, driver_ns)
        template = state_from_msg(driver.reset().state)
        driver.step(2)  # move: the recorded state is where the robot is now, not its reset state
        here = state_from_msg(driver.get_state().state)
        assert here.extra_values[:2] != template.extra_values[:2]
        goal = tmp_path / 'goal.yaml'
        out = _trl('driver', 'record-goal', driver_ns, goal)
        assert out.returncode == 0 and f'wrote the goal state of {driver_ns} to {goal}' in out.stdout, out.stderr
        [(name, got)] = load_states(goal, template, 'goal')
        assert name == 'goal' and got.vector().tolist() == here.vector().tolist()

        keys = tmp_path / 'keys.yaml'
        assert _trl('driver', 'record-keyframe', driver_ns, keys).returncode == 0
        driver.step(2)
        second = state_from_msg(driver.get_state().state)
        out = _trl('driver', 'record-keyframe', driver_ns, keys, '--name', 'corner')
        assert out.returncode == 0 and 'appended keyframe 1 (corner)' in out.stdout and '(2 in all)' in out.stdout
        named = load_states(keys, template, 'keyframe')
        assert [n for n, _ in named] == ['keyframe0', 'corner']
        assert [s.vector().tolist() for _, s in named] == [here.vector().tolist(), second.vector().tolist()]

        gone = _trl('driver', 'record-goal', '/nobody/sim_node', tmp_path / 'g2.yaml', '--timeout', '1')
        assert gone.returncode == 1 and 'trl driver record-goal: /nobody/sim_node/get_state: no such service' \
            in gone.stderr and not (tmp_path / 'g2.yaml').exists()
        (tmp_path / 'bad.yaml').write_text('not: a list\n')
        bad = _trl('driver', 'record-keyframe', driver_ns, tmp_path / 'bad.yaml')
        assert bad.returncode == 1 and 'a keyframe file is a non-empty list' in bad.stderr
        assert (tmp_path / 'bad.yaml').read_text() == 'not: a list\n'  # left as it was
    finally:
        link.close()
        assert stop_process(sim) == 0, (tmp_path / 'sim.log').read_text()[-2000:]
