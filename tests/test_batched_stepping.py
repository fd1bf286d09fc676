"""Batched stepping through ROS (issue 12, item 2): a worker with E environments sends its E step calls before it
waits for any, over one ServiceLink, so the round trips overlap; each environment is a driver of its own (a
sim_node with -p envs:=E hosts E of them under ~/env<k>/).

- ServiceLink: calls in flight at once keep their own retries and deadlines (a silent peer is a ServiceError
  naming it after timeout_s; a lost reply of another call is resent and answered meanwhile).
- A worker (A3C.train, E = 3) whose third driver refuses a step, or never answers it, reports an error naming
  that driver's step service and does not hang; the other lanes' steps were answered.
- A policy_node whose workers have more lanes than their sim node hosts environments exits 2 at start, one line
  naming a3c.envs_per_worker and the missing service.
- Lanes that are environments of one sim node serving ~/step_batch (check_drivers finds them) step in one
  StepBatch call per round, only the lanes stepped that round; a refused batch is a DriverRefused and a silent
  node a ServiceError, both naming step_batch; drivers without ~/step_batch (robot drivers) are stepped per lane.
- The node suite end to end with envs_per_worker 2: `trl train`'s plan (2 sim nodes with envs:=2, curriculum,
  tendency, policy) trains through the sim nodes' ~/step_batch, and every lane's episodes come from its own
  environment.
"""
import dataclasses
import os
import signal
import subprocess
import time

import pytest
from trl_msgs.msg import Action
from trl_msgs.srv import Step

from helpers.ros_proc import REPO, start_process, stop_process
from helpers.stub_driver import StubDriver
from trl_common.ros import convert
from trl_common.ros.driver_client import DriverClient, DriverRefused
from trl_common.ros.service_link import ServiceError, ServiceLink

pytestmark = pytest.mark.ros
SIM = str(REPO / 'ros2_ws/install/trl_sim/lib/trl_sim/sim_node')
POLICY = str(REPO / 'ros2_ws/install/trl_learning/lib/trl_learning/policy_node')


def _step(action=1):
    return Step.Request(action=Action(discrete=action))


def test_calls_in_flight_on_one_link_keep_their_own_retries_and_deadlines():
    base = f'/inflight{os.getpid()}'
    drivers = {mode: StubDriver(f'{base}/{mode}', mode) for mode in ('silent', 'lossy', 'ok')}
    link = ServiceLink('inflight_client', timeout_s=2.0, retry_after_s=0.3)
    try:
        for mode in drivers:  # the first call to a service waits for it: find them all before the clock runs
            assert link.client(Step, f'{base}/{mode}/step').wait_for_service(timeout_sec=30.0), mode
        started = time.monotonic()
        silent = link.start(Step, f'{base}/silent/step', _step())
        lossy = link.start(Step, f'{base}/lossy/step', _step(2))
        ok = link.start(Step, f'{base}/ok/step', _step(3))
        with pytest.raises(ServiceError, match=rf'^{base}/silent/step: no answer to \d+ attempts within 2.0 s'):
            link.wait(silent)
        waited = time.monotonic() - started
        assert 1.9 < waited < 6.0, waited
        # both answered while the link waited for the silent one; the lossy one's lost reply was sent again then,
        # though its own deadline has passed by now
        assert link.wait(ok).success and link.wait(lossy).success
        assert drivers['lossy'].steps == 2 and link.retries >= 2  # sent twice; the silent one was sent again too
        assert time.monotonic() - started < waited + 0.5
        assert not link.started
        with pytest.raises(ValueError, match='not started on this link, or was waited for already'):
            link.wait(ok)
    finally:
        link.close()
        for driver in drivers.values():
            driver.close()


def test_one_step_in_flight_per_driver_client():
    prefix = f'/oneflight{os.getpid()}/drv'
    driver = StubDriver(prefix, 'ok')
    link = ServiceLink('oneflight_client', timeout_s=5.0, retry_after_s=1.0)
    try:
        client = DriverClient(link, prefix)
        client.step_async(1)
        with pytest.raises(RuntimeError, match=f'{prefix}/step: called while a step is in flight'):
            client.step_async(2)
        with pytest.raises(RuntimeError, match='in flight'):
            client.reset()
        assert client.step_wait().success
        with pytest.raises(RuntimeError, match='step_wait without a step_async'):
            client.step_wait()
        assert client.step(0).success and driver.steps == 2
    finally:
        link.close()
        driver.close()


def test_the_steps_of_e_environments_overlap():
    """Three lanes on three drivers that each take 0.4 s a step: sent together and then awaited, the three steps
    take about one step's time (one after the other: 1.2 s)."""
    from trl_learning.ros.workers import Endpoints, SimServiceEnv, WorkerLink
    base = f'/overlap{os.getpid()}'
    drivers = [StubDriver(f'{base}/d{lane}', 'slow', delay_s=0.4) for lane in range(3)]
    link = WorkerLink(0, Endpoints(sim_node_format=base + '/d{lane}', timeout_s=10.0, retry_after_s=5.0,
                                   envs_per_worker=3), node_name='overlap_client')
    try:
        envs = [SimServiceEnv(link, lane) for lane in range(3)]
        assert [env.prefix for env in envs] == [f'{base}/d{lane}' for lane in range(3)]
        for env in envs:
            env.reset_to(None)
        times = []
        for _ in range(3):
            started = time.monotonic()
            for env in envs:
                env.step_async(1)
            steps = [env.step_wait() for env in envs]
            times.append(time.monotonic() - started)
            assert all(s.reward_terms == {'task': 0.0} and not s.terminated for s in steps)
        assert min(times) < 0.8, times
        assert [d.steps for d in drivers] == [3, 3, 3]
    finally:
        link.close()
        for driver in drivers:
            driver.close()


@pytest.mark.timeout(180)
@pytest.mark.parametrize('mode,needle', [
    ('refuse', r'worker 0: DriverRefused: {p}/env2/step refused: emergency stop pressed \(3 failed steps in a row\)'),
    ('silent', r'worker 0: ServiceError: {p}/env2/step: no answer to \d+ attempts within 6.0 s .*\(3 failed steps '
               r'in a row\)'),
])
def test_a_worker_whose_driver_refuses_or_hangs_names_it_and_does_not_hang(tmp_path, mode, needle):
    """Lanes 0 and 1: a sim_node with envs:=2, stepped through its ~/step_batch; lane 2: a driver of its own (no
    step_batch) that refuses every step, or never answers: each failed step ends lane 2's episode truncated, and
    the third in a row stops the run naming the driver."""
    from trl_learning.a3c import A3C, A3CConfig
    from trl_learning.ros.workers import Endpoints, SimEnvFactory, check_drivers
    ns = f'/bad{mode}{os.getpid()}'
    prefix = f'{ns}/sim_node'
    sim = start_process([SIM, '--ros-args', '-p', 'task:=maze7', '-p', 'seed:=3', '-p', 'envs:=2', '-r',
                         f'__ns:={ns}'], tmp_path / 'sim.log')
    bad = StubDriver(f'{prefix}/env2', mode)
    probe = ServiceLink('bad_driver_probe', timeout_s=30.0)
    try:
        envs = [DriverClient(probe, f'{prefix}/env{k}') for k in range(2)]
        for env in envs:
            env.reset()
        endpoints = Endpoints(sim_node_format=prefix, curriculum='', tendency='', timeout_s=6.0, retry_after_s=1.0,
                              envs_per_worker=3)
        batched = check_drivers(probe, endpoints, 1)
        assert batched == (0, 1)  # the sim node hosts two environments; env2 is another driver's
        endpoints = dataclasses.replace(endpoints, step_batch_lanes=batched)
        a3c = A3C(A3CConfig(workers=1, envs_per_worker=3, t_max=5), (5, 9, 9), 4)
        started = time.monotonic()
        with pytest.raises(RuntimeError, match=needle.format(p=prefix)):
            a3c.train(SimEnvFactory(endpoints), 10_000, timeout_s=120.0)
        assert time.monotonic() - started < 60
        assert bad.steps >= 3
        for env in envs:  # the other two lanes were stepped in the same batch, and answered
            assert convert.state_from_msg(env.get_state().state).extra_values[2] >= 1
    finally:
        probe.close()
        bad.close()
        assert stop_process(sim) == 0, (tmp_path / 'sim.log').read_text()[-2000:]


@pytest.mark.timeout(120)
def test_a_driver_that_fails_now_and_then_costs_truncated_episodes_not_the_run():
    """A driver refusing every second step: each refusal ends its episode as truncated (reported like any
    episode) and the next episode starts afresh; never two failures in a row, so training goes on to the end."""
    from trl_learning.a3c import A3C, A3CConfig
    from trl_learning.ros.workers import Endpoints, SimEnvFactory
    prefix = f'/flaky{os.getpid()}/driver'
    flaky = StubDriver(prefix, 'flaky')
    try:
        endpoints = Endpoints(sim_node_format=prefix, curriculum='', tendency='', timeout_s=6.0, retry_after_s=1.0)
        a3c = A3C(A3CConfig(workers=1, t_max=5), (5, 9, 9), 4)
        outcomes = a3c.train(SimEnvFactory(endpoints), 60, timeout_s=100.0)
        assert a3c.global_steps >= 60 and flaky.steps >= 60  # a refused step counts as a step (it was taken)
        # every second step refused: episodes of 2 steps, each ended (truncated) by a refusal, all reported
        assert len(outcomes) >= 25 and all(o.steps <= 2 and not o.success for o in outcomes)
    finally:
        flaky.close()


@pytest.mark.timeout(120)
def test_lanes_of_one_sim_node_step_in_one_call_and_drivers_without_step_batch_per_lane(tmp_path):
    """A sim_node with envs:=3: check_drivers batches its three lanes; each round is one StepBatch call for the
    lanes stepped in it (lane 1, its episode over, sits one out); a refused batch is a DriverRefused naming
    step_batch in every lane of the round and steps none; a node that does not answer is a ServiceError naming
    step_batch after timeout_s. Two stub drivers without ~/step_batch: not batched, each lane its own ~/step."""
    from trl_learning.ros.workers import Endpoints, SimServiceEnv, WorkerLink, check_drivers
    ns = f'/batchlanes{os.getpid()}'
    node = f'{ns}/a/sim_node'
    sim = start_process([SIM, '--ros-args', '-p', 'task:=maze7', '-p', 'seed:=3', '-p', 'envs:=3', '-r',
                         f'__ns:={ns}/a'], tmp_path / 'sim.log')
    stubs = [StubDriver(f'{ns}/b/sim_node/env{k}', 'ok') for k in range(2)]
    # driver_failures 1: every failed step raises (the truncation of an episode is the next test's)
    sim_end = Endpoints(sim_node_format=node, curriculum='', tendency='', timeout_s=5.0, retry_after_s=1.0,
                        envs_per_worker=3, driver_failures=1)
    stub_end = dataclasses.replace(sim_end, sim_node_format=f'{ns}/b/sim_node', envs_per_worker=2)
    probe = ServiceLink('batch_lanes_probe', timeout_s=30.0)
    link_a = WorkerLink(0, sim_end, node_name='batch_lanes_a')
    link_b = WorkerLink(0, stub_end, node_name='batch_lanes_b')
    stopped = False
    try:
        drivers = [DriverClient(probe, f'{node}/env{k}') for k in range(3)]
        for driver in drivers:  # up (its start takes seconds) before the 5 s clock of the links runs
            driver.reset()

        def counters():
            return [convert.state_from_msg(d.get_state().state).extra_values[2] for d in drivers]
        batched = check_drivers(link_a, sim_end, 1)
        assert batched == (0, 1, 2)
        assert check_drivers(link_b, stub_end, 1) == ()  # no ~/step_batch: per lane
        link_a.endpoints = dataclasses.replace(sim_end, step_batch_lanes=batched)
        envs = [SimServiceEnv(link_a, lane) for lane in range(3)]
        for env in envs:
            env.reset_to(None)
        stepper = link_a.steppers[node]
        for active in ([0, 1, 2], [0, 1, 2], [0, 2]):
            for i in active:
                envs[i].step_async(2)
            steps = [envs[i].step_wait() for i in active]
            assert all(s.observation.shape == (9, 9) and 'task' in s.reward_terms for s in steps)
        assert stepper.calls == 3 and counters() == [3, 2, 3]
        envs[0].step_async(9)
        envs[2].step_async(1)
        for i in (0, 2):  # the whole batch was refused: each lane of the round hears of it
            with pytest.raises(DriverRefused, match=rf'^{node}/step_batch refused: step_batch: env 0: action 9 '):
                envs[i].step_wait()
        assert counters() == [3, 2, 3]
        envs[1].step_async(2)
        assert not envs[1].step_wait().terminated and counters() == [3, 3, 3]
        os.kill(sim.pid, signal.SIGSTOP)
        stopped = True
        envs[1].step_async(2)
        with pytest.raises(ServiceError, match=rf'^{node}/step_batch: no answer to \d+ attempts within 5.0 s'):
            envs[1].step_wait()
        os.kill(sim.pid, signal.SIGCONT)
        stopped = False
        lanes = [SimServiceEnv(link_b, lane) for lane in range(2)]
        assert all(env.batch is None for env in lanes)
        for env in lanes:
            env.reset_to(None)
        for _ in range(3):
            for env in lanes:
                env.step_async(1)
            assert all(env.step_wait().reward_terms == {'task': 0.0} for env in lanes)
        assert [stub.steps for stub in stubs] == [3, 3] and not link_b.steppers
    finally:
        if stopped:
            os.kill(sim.pid, signal.SIGCONT)
        for lnk in (probe, link_a, link_b):
            lnk.close()
        for stub in stubs:
            stub.close()
        assert stop_process(sim) == 0, (tmp_path / 'sim.log').read_text()[-2000:]


def test_more_lanes_than_the_sim_node_hosts_is_a_one_line_exit_2(tmp_path):
    ns = f'/few{os.getpid()}'
    sim = start_process([SIM, '--ros-args', '-p', 'task:=maze7', '-p', 'envs:=2', '-r', f'__ns:={ns}/w0'],
                        tmp_path / 'sim.log')
    try:
        out = subprocess.run([POLICY, '--ros-args', '-r', f'__ns:={ns}', '-p', f'sim_node_format:={ns}/w{{worker}}/'
                              'sim_node', '-p', "curriculum:=''", '-p', 'variant:=plain', '-p', 'a3c.workers:=1',
                              '-p', 'a3c.envs_per_worker:=3', '-p', 'service_timeout_s:=3.0',
                              '-p', 'service_retry_s:=1.0'], capture_output=True, text=True, timeout=90)
    finally:
        assert stop_process(sim) == 0, (tmp_path / 'sim.log').read_text()[-2000:]
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert out.returncode == 2 and len(lines) == 1, out.stdout + out.stderr
    assert lines[0].startswith(f'policy_node: parameter a3c.envs_per_worker = 3: lane 2 of worker 0 has no driver '
                               f'(no service {ns}/w0/sim_node/env2/'), lines[0]
    assert 'envs:=3' in lines[0]


@pytest.mark.timeout(300)
def test_the_node_suite_trains_with_two_environments_per_worker(tmp_path):
    """trl train's plan with --envs-per-worker 2 on the system test's 5 x 5 maze (2 sim nodes with envs:=2, the
    curriculum's sim node, tendency, curriculum, policy; variant trl): the policy node trains to max_env_steps and
    exits 0, every lane finishes episodes, and each of the four environments was stepped (its episode counter is
    not 0: nothing resets an environment after its last step)."""
    from helpers.train_run import CONFIG, rows
    from trl_tools import launch_plan
    from trl_tools.supervisor import Supervisor
    from trl_tools.train import write_task_files
    run = tmp_path / 'run'
    cfg = launch_plan.resolve(launch_plan.task_config(str(CONFIG)), run, workers=2, envs=2)
    run.mkdir()
    write_task_files(cfg, run)
    cfg.params('policy_node').update(max_env_steps=1200, checkpoint_every_steps=1200)
    launch_plan.write_params(cfg, run / 'params.yaml')
    nodes = launch_plan.plan(cfg)
    assert [n.extra for n in nodes if n.name.startswith('sim_worker')] == [
        ['-p', 'envs:=2'], ['-p', 'envs:=2', '-p', 'clock:=false', '-p', 'tf:=false']]  # one /clock: worker 0's
    sup = Supervisor(run, run / 'params.yaml')
    started = time.monotonic()
    try:
        for spec in nodes:
            sup.start(spec)
        policy = next(r for r in sup.running if r.spec.name == 'policy_node')
        code = sup.wait(policy, 180)
        took = time.monotonic() - started
        assert code == 0, (run / 'logs' / 'policy_node.log').read_text()[-3000:]
        assert sup.dead() is None or sup.dead().spec.name == 'policy_node'
        link = ServiceLink('suite_envs_probe', timeout_s=30.0)
        try:
            counters = {(w, k): convert.state_from_msg(DriverClient(link, f'/trl/worker{w}/sim_node/env{k}')
                                                       .get_state().state).extra_values[2]
                        for w in range(2) for k in range(2)}
        finally:
            link.close()
    finally:
        sup.stop_all()
    metrics = rows(run / 'metrics.csv')
    import torch
    # the checkpoint counts every step; metrics.csv only those up to the last finished episode
    saved = torch.load(run / 'policy.pt', weights_only=True)['counters']['global_steps']
    assert saved >= 1200 and int(metrics[-1]['env_steps']) <= saved
    assert {int(r['worker']) for r in metrics} == {0, 1, 2, 3}, 'a lane finished no episode'
    assert all(v > 0 for v in counters.values()), counters
    # the lanes of each sim node were stepped through its ~/step_batch, one call per worker step
    policy_log = (run / 'logs' / 'policy_node.log').read_text()
    assert "lanes [0, 1, 2, 3] step through their sim node's ~/step_batch" in policy_log, policy_log[-3000:]
    for w in range(2):
        assert 'first ~/step_batch served: envs [0, 1]' in (run / 'logs' / f'sim_worker{w}.log').read_text()
    print(f'\nnode suite, 2 workers x 2 environments, maze5: {len(metrics)} episodes, '
          f'{metrics[-1]["env_steps"]} env steps, {took:.1f} s with start-up')


@pytest.mark.timeout(120)
def test_a_reset_without_an_answer_is_called_again_and_a_driver_that_stays_silent_is_named():
    """A worker's reset whose replies are lost (after the link's retries, past the deadline) is made again as a
    new call: two lost calls and the third answered is a start; driver_failures (3) lost calls stop the lane,
    naming the driver's reset."""
    from trl_learning.ros.workers import Endpoints, SimServiceEnv, WorkerLink
    prefix = f'/lostreset{os.getpid()}'
    stubs = [StubDriver(f'{prefix}/d{k}/driver', reset_lost=lost) for k, lost in enumerate((2, 3))]
    endpoints = Endpoints(sim_node_format=prefix + '/d{worker}/driver', curriculum='', tendency='', timeout_s=1.0,
                          retry_after_s=0.5)
    link = WorkerLink(0, endpoints, node_name='lost_reset_client')
    try:
        assert SimServiceEnv(link, 0).reset_to(None).shape == (9, 9)
        assert len(stubs[0].reset_ids) == 3  # two calls lost, the third answered
        with pytest.raises(ServiceError, match=rf'^{prefix}/d1/driver/reset: no answer to \d+ attempts within 1.0 s '
                                               r'.*\(3 failed calls in a row\)'):
            SimServiceEnv(link, 1).reset_to(None)
        assert len(stubs[1].reset_ids) == 3
    finally:
        link.close()
        for stub in stubs:
            stub.close()
