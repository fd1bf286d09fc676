"""`trl driver check`: passes on sim_node for every task, and fails with the right reason on a driver with one
deliberate fault (one per kind), exiting 1."""
import os
import subprocess

import pytest

from helpers.broken_driver import BrokenDriver
from helpers.ros_proc import REPO, start_process, stop_process
from helpers.train_run import TRL
from trl_tools.ros.driver_check import check_driver, format_table

pytestmark = pytest.mark.ros
SIM = str(REPO / 'ros2_ws/install/trl_sim/lib/trl_sim/sim_node')


@pytest.mark.timeout(300)
def test_every_tasks_sim_node_passes_the_check(tmp_path):
    tasks = ('maze7', 'grasp', 'conveyance', 'pick_and_place', 'mario')
    sims = {t: start_process([SIM, '--ros-args', '-p', f'task:={t}', '-r', f'__ns:=/chk{os.getpid()}/{t}'],
                             tmp_path / f'{t}.log') for t in tasks}
    try:
        for task in tasks:
            rows = check_driver(f'/chk{os.getpid()}/{task}/sim_node', timeout_s=60.0)
            assert all(r.ok for r in rows), format_table(task, rows)
            assert [r.name for r in rows] == ['services', 'task spec', 'reset', 'actions', 'bad action',
                                              'round trip', 'bad states', 'episode end', 'latency']
        out = subprocess.run([TRL, 'driver', 'check', f'/chk{os.getpid()}/maze7/sim_node'], capture_output=True,
                             text=True, timeout=120)
        assert out.returncode == 0 and '9 of 9 checks passed' in out.stdout, out.stdout + out.stderr
    finally:
        for task, sim in sims.items():
            assert stop_process(sim) == 0, (tmp_path / f'{task}.log').read_text()[-2000:]


@pytest.mark.parametrize('fault,check,reason', [
    ('accepts_bad_action', 'bad action', 'step(4), out of range: accepted (success = true)'),
    ('moves_on_refusal', 'bad action', 'step(4), out of range: refused, but the state changed'),
    ('both_flags', 'episode end', 'terminated and truncated both set'),
    ('bad_shape', 'reset', 'reset: image of shape [8, 8], the task spec says [9, 9]'),
    ('no_round_trip', 'round trip', 'get_state -> set_state -> get_state differs by'),
    ('accepts_inf', 'bad states', 'set_state with an infinite extra: accepted'),
    ('never_ends', 'episode end', 'no terminated or truncated after max_steps = 30 steps'),
    ('unknown_counter', 'reset', "task spec's episode_counters ['elapsed'] are not extras of get_state's state"),
])
def test_a_driver_with_one_fault_fails_the_check_that_covers_it(fault, check, reason):
    driver = BrokenDriver(f'/broken{os.getpid()}_{fault}', fault)
    try:
        rows = check_driver(driver.prefix, timeout_s=10.0)
    finally:
        driver.close()
    failed = {r.name: r.detail for r in rows if not r.ok}
    assert check in failed and reason in failed[check], format_table(driver.prefix, rows)
    table = format_table(driver.prefix, rows)
    assert f'FAIL  {check}' in table and 'checks passed; failed: ' in table


def test_a_driver_that_is_not_there_fails_at_the_services_and_exits_1():
    out = subprocess.run([TRL, 'driver', 'check', '/nobody/driver', '--timeout', '1'], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 1, out.stdout + out.stderr
    assert 'FAIL  services' in out.stdout and 'no service /nobody/driver/reset' in out.stdout
    assert 'task spec' not in out.stdout  # nothing else can be checked
