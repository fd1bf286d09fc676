"""Lost replies with several clients on one rclpy service (ros2/rmw#372; measured here before the retry: 4 clients
lost 33 of 38,366 calls in 60 s), and the project's answer to it: WorkerLink sends an unanswered call again with the
same request_id, and the servers answer a repeated id from their ReplyCache instead of acting twice.

- Four client processes (tests/helpers/episode_client.py) run episodes on one sim_node at once for ~8 s: no
  episode may fail. The totals (calls, retries) are printed (-s, or the log).
- In-process and deterministic: a Step server that drops the first reply of every 3rd request_id (a real lost
  reply: it is never sent); a WorkerLink with retry_after_s = 0.2 gets every answer, the server acts once per
  request_id, and the link retried exactly as often as replies were dropped.
"""
import json
import os
import select
import subprocess
import time

import pytest
from trl_msgs.msg import Action
from trl_msgs.srv import Step

from helpers.ros_proc import REPO, python, start_process, stop_process
from helpers.thread_node import ThreadNode
from trl_learning.ros.workers import Endpoints, ServiceError, WorkerLink
from trl_common.ros.node_runtime import guarded
from trl_common.reply_cache import ReplyCache

pytestmark = pytest.mark.ros
SIM = str(REPO / 'ros2_ws/install/trl_sim/lib/trl_sim/sim_node')
CLIENT = str(REPO / 'tests/helpers/episode_client.py')
CLIENTS, SECONDS = 4, 8.0


def _readline(proc, timeout, what):
    """The next stdout line of a client, or AssertionError after `timeout` (select: no thread, no sleep)."""
    ready, _, _ = select.select([proc.stdout], [], [], timeout)
    assert ready, f'{what}: nothing within {timeout} s'
    line = proc.stdout.readline()
    assert line, f'{what}: the client ended (exit {proc.wait(timeout=5)})'
    return line.strip()


def test_four_clients_on_one_sim_node_lose_no_episode(tmp_path):
    sim = start_process([SIM, '--ros-args', '-p', 'task:=maze7', '-r', '__ns:=/loss'], tmp_path / 'sim.log')
    clients = []
    try:
        for i in range(CLIENTS):
            with open(tmp_path / f'client{i}.log', 'w') as log:  # stderr: rcl logs (the retries' warnings)
                clients.append(subprocess.Popen(
                    [python(), CLIENT, '--sim', '/loss/sim_node', '--seconds', str(SECONDS), '--client', str(i)],
                    stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=log, text=True, start_new_session=True))
        for i, proc in enumerate(clients):
            line = _readline(proc, 60.0, f'client {i} ready')
            assert line == 'ready', line
        for proc in clients:  # the barrier: all four step at once
            proc.stdin.write('go\n')
            proc.stdin.flush()
        results = []
        for i, proc in enumerate(clients):
            out, _ = proc.communicate(timeout=SECONDS + 30)
            assert proc.returncode == 0, (tmp_path / f'client{i}.log').read_text()[-2000:]
            results.append(json.loads(out.strip().splitlines()[-1]))
        assert sim.poll() is None, (tmp_path / 'sim.log').read_text()[-2000:]
    finally:
        for proc in clients:
            stop_process(proc)
        code = stop_process(sim)
    calls, retries = sum(r['calls'] for r in results), sum(r['retries'] for r in results)
    episodes = sum(r['episodes'] for r in results)
    print(f'\n{CLIENTS} clients on one sim_node for {SECONDS:.0f} s: {calls} calls, {episodes} episodes, {retries} '
          f'retries (replies not there after 1 s: lost, answered again from the reply cache); per client: '
          f'{[(r["calls"], r["retries"]) for r in results]}')
    assert code == 0, (tmp_path / 'sim.log').read_text()[-2000:]
    assert all(r['failed'] == 0 for r in results), [r['errors'] for r in results]
    # a floor of work, not a speed goal (bench/ holds those): each client stepped enough for lost replies to show
    # (alone one makes a few hundred calls a second; beside a training on 2 cores one made 395 in the 8 s)
    assert all(r['calls'] >= 100 for r in results), results


class LossyStepServer(ThreadNode):
    """A Step service in a context of its own, spun in a daemon thread. The first reply to every 3rd request_id
    (the 3rd, 6th, ... id it sees) is never sent; `acts` counts the handler's runs per request_id."""

    def __init__(self, name, cache):
        super().__init__('lossy_step_server')
        self.acts, self.ids, self.dropped = {}, [], 0
        self._current = None  # request_id of the request whose reply is being sent (one executor thread)
        self._replied = set()
        callback = guarded(self.node.get_logger(), self._step, cache)

        def on_request(request, response):
            self._current = int(request.request_id)
            if self._current not in self.ids:
                self.ids.append(self._current)
            return callback(request, response)
        self.service = self.node.create_service(Step, name, on_request)
        send = self.service.send_response

        def lossy_send(response, header):
            rid = self._current
            first = rid not in self._replied
            self._replied.add(rid)
            if first and (self.ids.index(rid) + 1) % 3 == 0:
                self.dropped += 1  # lost: the client never hears of it
                return
            send(response, header)
        self.service.send_response = lossy_send
        self.start('lossy_step_server')

    def _step(self, request, response):
        rid = int(request.request_id)
        self.acts[rid] = self.acts.get(rid, 0) + 1
        response.success = True
        response.message = f'acted on {request.action.discrete}'
        return response


def lost_reply_run(calls=30, cache_factory=ReplyCache, retry_after_s=0.2, timeout_s=10.0):
    """`calls` Step calls through WorkerLink against the lossy server: (answers, server, link.retries)."""
    name = f'/lossy{os.getpid()}/step'
    server = LossyStepServer(name, cache_factory() if cache_factory else None)
    link = None
    try:
        link = WorkerLink(0, Endpoints(timeout_s=timeout_s, retry_after_s=retry_after_s), node_name='lossy_client')
        answers = [link.call(Step, name, Step.Request(action=Action(discrete=i))) for i in range(calls)]
        return answers, server, link.retries
    finally:
        if link is not None:
            link.close()
        server.close()


def test_a_lost_reply_is_retried_with_its_request_id_and_acted_on_once():
    started = time.monotonic()
    answers, server, retries = lost_reply_run()
    assert [(a.success, a.message) for a in answers] == [(True, f'acted on {i}') for i in range(30)]
    assert len(server.ids) == 30 and set(server.acts) == set(server.ids)
    assert all(n == 1 for n in server.acts.values()), server.acts  # the retries were answered from the cache
    assert server.dropped == 10 and retries == server.dropped, (server.dropped, retries)
    assert time.monotonic() - started < 30


def test_a_peer_that_never_answers_is_an_error_after_timeout_s_even_with_a_longer_retry_wait():
    """The first attempt's wait is capped at the call's deadline (a retry_after_s above timeout_s once hung)."""
    started = time.monotonic()
    with pytest.raises(ServiceError, match='no answer to 1 attempts within 2.0 s'):
        lost_reply_run(calls=3, retry_after_s=1e6, timeout_s=2.0)  # the third call's reply is dropped
    assert time.monotonic() - started < 20


def test_the_tests_call_service_sends_a_lost_call_again_with_its_id():
    """helpers.ros_proc.call_service, which the tests' own calls use: a Step whose first reply is lost (the stub's
    'lossy' step) is sent again with the same, fresh request_id and answered; a step that is never answered
    raises TimeoutError by the deadline. Before the retry a lost first reply (CI: a sim node's reset under load)
    failed the test that made it."""
    from helpers.ros_proc import call_service, ros_client
    from helpers.stub_driver import StubDriver
    lossy, silent = StubDriver('/helper_lossy/driver', step='lossy'), StubDriver('/helper_silent/driver', step='silent')
    try:
        with ros_client('helper_retry_client') as (node, executor):
            clients = {stub: node.create_client(Step, f'{stub.prefix}/step') for stub in (lossy, silent)}
            assert all(client.wait_for_service(timeout_sec=10.0) for client in clients.values())
            request = Step.Request(action=Action(discrete=0))
            assert call_service(node, executor, clients[lossy], request, retry_s=0.2).success
            assert request.request_id != 0 and lossy.steps == 2  # the first and its retry, one id
            began = time.monotonic()
            with pytest.raises(TimeoutError, match='no answer from /helper_silent/driver/step within 1.0 s'):
                call_service(node, executor, clients[silent], Step.Request(action=Action(discrete=0)), timeout=1.0,
                             retry_s=0.2)
            assert silent.steps >= 3 and time.monotonic() - began < 5.0
    finally:
        lossy.close()
        silent.close()
