"""Workers on other hosts: the learner in one network namespace, the drivers in another, joined by a veth pair
(two hosts on one subnet, as far as DDS can tell), with TRL_NETWORK=multi-host (subnet discovery, no loopback
profile) on both sides. `trl train --drivers external` trains to the end of its step budget, and a cut of the
link in the middle (3 s down) is survived by the calls' retries. Needs root for `ip netns`; skipped, saying so,
without it."""
import json
import os
import subprocess
import time

import pytest
import yaml

from helpers.ros_proc import REPO, start_process, stop_process
from helpers.train_run import CONFIG, no_orphans

pytestmark = pytest.mark.ros
DRIVER = REPO / 'ros2_ws/install/trl_driver_template/lib/trl_driver_template/grid_driver'
GOAL = """- name: goal
  joints: {base_x: 5.0, base_y: 6.0}
  extras: {elapsed: 0.0}
"""


def _ip(*args):
    return subprocess.run(['ip', *args], capture_output=True, text=True, timeout=30)


@pytest.fixture
def two_hosts():
    tag = os.getpid() % 100000
    a, b, va, vb = f'trlA{tag}', f'trlB{tag}', f'tva{tag}', f'tvb{tag}'
    if os.geteuid() != 0 or _ip('netns', 'add', a).returncode != 0:
        pytest.skip('needs root and ip netns (network namespaces) to make two hosts')
    try:
        steps = [('netns', 'add', b), ('link', 'add', va, 'type', 'veth', 'peer', 'name', vb),
                 ('link', 'set', va, 'netns', a), ('link', 'set', vb, 'netns', b),
                 ('-n', a, 'addr', 'add', '10.78.0.1/24', 'dev', va),
                 ('-n', b, 'addr', 'add', '10.78.0.2/24', 'dev', vb),
                 ('-n', a, 'link', 'set', va, 'up'), ('-n', b, 'link', 'set', vb, 'up'),
                 ('-n', a, 'link', 'set', 'lo', 'up'), ('-n', b, 'link', 'set', 'lo', 'up'),
                 ('-n', a, 'route', 'add', '224.0.0.0/4', 'dev', va),  # multicast: DDS discovery
                 ('-n', b, 'route', 'add', '224.0.0.0/4', 'dev', vb)]
        for step in steps:
            out = _ip(*step)
            assert out.returncode == 0, (step, out.stderr)
        yield a, b, va
    finally:
        _ip('netns', 'del', a)
        _ip('netns', 'del', b)


def _in(netns, command, domain):
    """`command` in `netns`, with the project's environment for several hosts."""
    script = (f'cd {REPO} && export TRL_NETWORK=multi-host ROS_DOMAIN_ID={domain} && . ./env.sh >/dev/null && '
              f'exec {command}')
    return ['ip', 'netns', 'exec', netns, 'bash', '-c', script]


@pytest.mark.timeout(900)
@pytest.mark.slow
def test_the_learner_trains_drivers_on_another_host_and_survives_a_cut_link(two_hosts, tmp_path):
    learner, drivers, link = two_hosts
    domain = 100 + os.getpid() % 100
    procs = [start_process(_in(drivers, f'{DRIVER} --ros-args -r __ns:={ns}', domain), tmp_path / f'd{i}.log')
             for i, ns in enumerate(('/robot0', '/robot1', '/robot_sim'))]
    try:
        (tmp_path / 'goal.yaml').write_text(GOAL)
        data = yaml.safe_load(CONFIG.read_text())
        data['trl_train'].update(drivers='external', goal=str(tmp_path / 'goal.yaml'), max_minutes=8.0)
        del data['/**/sim_node']
        data['/**/policy_node']['ros__parameters'].update(sim_node_format='/robot{worker}/driver')
        data['/**/curriculum_node']['ros__parameters'].update(driver='/robot_sim/driver')
        data['/**/tendency_node']['ros__parameters'].update(task_spec='/robot0/driver/task_spec')
        config = tmp_path / 'two_hosts.yaml'
        config.write_text(yaml.safe_dump(data, sort_keys=False))
        check = subprocess.run(_in(learner, './trl driver check /robot0/driver --timeout 30', domain),
                               capture_output=True, text=True, timeout=120)
        assert check.returncode == 0 and '9 of 9 checks passed' in check.stdout, check.stdout + check.stderr
        runs = tmp_path / 'runs'
        train = start_process(_in(learner, f'./trl train {config} --budget-steps 8000 --runs {runs}', domain),
                              tmp_path / 'train.log')
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline:
            metrics = list(runs.glob('*/metrics.csv'))
            if metrics and len(metrics[0].read_text().splitlines()) > 20:
                break
            assert train.poll() is None, (tmp_path / 'train.log').read_text()[-3000:]
            time.sleep(1)
        run = metrics[0].parent
        before = len(metrics[0].read_text().splitlines())
        assert _ip('-n', learner, 'link', 'set', link, 'down').returncode == 0  # the cable is pulled ...
        time.sleep(3)
        assert _ip('-n', learner, 'link', 'set', link, 'up').returncode == 0  # ... and plugged back in
        rc = train.wait(timeout=600)
        out = (tmp_path / 'train.log').read_text()
        summary = json.loads((run / 'summary.json').read_text())
        assert rc == (0 if summary['mastered'] else 1), out[-3000:]
        assert len((run / 'metrics.csv').read_text().splitlines()) > before  # it trained on after the cut
        assert 'all 3 drivers are there' in out and summary['env_steps'] >= 8000, out[-3000:]  # bounded by its budget
        assert summary['ended'] in ('the curriculum is done', 'the budget of 8,000 env steps is spent')
        assert not no_orphans(run)
    finally:
        for proc in procs:
            stop_process(proc)
