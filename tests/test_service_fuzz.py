"""A seeded fuzz of every service of sim_node, tendency_node and curriculum_node (and the tendency node's ~/train
action), each node its own process in its own namespace: a few hundred malformed requests (wrong image encodings,
sizes and data lengths, 10 kB names, NaN and inf, unknown and duplicate names, negative and huge indices, actions
out of range or of the wrong kind, made-up start_ids and phase indices, more observations or keyframes than the
caps, empty requests, request ids replayed or reused on another service; tests/helpers/fuzz_requests.py).

Each gets an answer with success = false and a message of 1 to 300 characters
(trl_common.ros.node_runtime.MESSAGE_LIMIT), or, where the request is valid by the interface (GetState,
SampleStart's free-form worker_id) or replays a request_id, the answer the classification says. Afterwards every
node is up and nothing changed: sim_node's TaskState is the one from before the fuzz (checked after every sim
request too), the tendency node's probabilities are the same and it holds nothing (a valid episode afterwards is all
it holds), and the curriculum counted no fuzz outcome while its refused_outcomes grew by exactly the refused
reports. TRL_FUZZ_SEED=<n> runs another stream, TRL_FUZZ_VERBOSE=1 prints every answer (with -s)."""
import os
import time

import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from trl_msgs.action import TrainTendency
from trl_msgs.msg import Action, LabelledEpisode, PhaseStatus
from trl_msgs.srv import (EvaluateTendency, GetState, ReportOutcome, Reset, SampleStart, SetKeyframes, SetState,
                          Step, SubmitEpisodes)

from helpers.fuzz_requests import Context, fuzz_cases, mono8_observation
from helpers.ros_proc import REPO, start_process, stop_process
from trl_learning.ros.workers import Endpoints, ServiceError, WorkerLink
from trl_sim.goals import goal_state
from trl_sim.maze import FREE, WALL
from trl_common.ros.node_runtime import MESSAGE_LIMIT
from trl_common.ros.convert import state_to_msg
from trl_common.state_files import save_states
from trl_sim.tasks import make_task

pytestmark = pytest.mark.ros
LIB = REPO / 'ros2_ws/install'
SIM = str(LIB / 'trl_sim/lib/trl_sim/sim_node')
TENDENCY = str(LIB / 'trl_learning/lib/trl_learning/tendency_node')
CURRICULUM = str(LIB / 'trl_learning/lib/trl_learning/curriculum_node')
SEED = int(os.environ.get('TRL_FUZZ_SEED', '20261215'))
VERBOSE = bool(os.environ.get('TRL_FUZZ_VERBOSE'))  # print every request's label and answer (with -s)
MAX_REQUEST_OBSERVATIONS, MAX_KEYFRAMES, OBS_SHAPE = 64, 8, (9, 9)

# fully qualified names, one namespace per node
SIM_NODE, TENDENCY_NODE, CURRICULUM_NODE = '/fzs/sim_node', '/fzt/tendency_node', '/fzc/curriculum_node'
DRIVER = '/fzc/driver/sim_node'
ENDPOINTS = {
    'sim/reset': (Reset, f'{SIM_NODE}/reset'), 'sim/step': (Step, f'{SIM_NODE}/step'),
    'sim/set_state': (SetState, f'{SIM_NODE}/set_state'), 'sim/get_state': (GetState, f'{SIM_NODE}/get_state'),
    'tendency/evaluate': (EvaluateTendency, f'{TENDENCY_NODE}/evaluate'),
    'tendency/submit': (SubmitEpisodes, f'{TENDENCY_NODE}/submit'),
    'tendency/train': (TrainTendency, f'{TENDENCY_NODE}/train'),
    'curriculum/sample': (SampleStart, f'{CURRICULUM_NODE}/sample_start'),
    'curriculum/report': (ReportOutcome, f'{CURRICULUM_NODE}/report_outcome'),
    'curriculum/set_keyframes': (SetKeyframes, f'{CURRICULUM_NODE}/set_keyframes'),
}


def state_key(msg):
    """A TaskState message without its stamps: what 'unchanged' compares."""
    j = msg.joints
    return (msg.header.frame_id, list(j.name), list(j.position), list(j.velocity), list(j.effort),
            list(msg.object_names), [repr(p) for p in msg.object_poses], [repr(t) for t in msg.object_twists],
            list(msg.extra_names), list(msg.extra_values))


class Client:
    """One WorkerLink (the project's client: retries with request ids) for every endpoint, and calls that send a
    chosen request_id (a replay) with the same retry."""

    def __init__(self):
        self.link = WorkerLink(0, Endpoints(timeout_s=15.0, retry_after_s=2.0), node_name='fuzz_client')

    def call(self, key, request, request_id=None):
        srv, name = ENDPOINTS[key]
        if key == 'tendency/train':
            return self.link.run_action(srv, name, request)
        if request_id is None:
            return self.link.call(srv, name, request)
        request.request_id = request_id
        client = self.link.client(srv, name)
        deadline = time.monotonic() + self.link.endpoints.timeout_s
        while not client.service_is_ready():
            if time.monotonic() > deadline:
                raise ServiceError(f'{name}: no such service')
            self.link.executor.spin_once(timeout_sec=0.05)
        wait = self.link.endpoints.retry_after_s
        while True:  # a lost reply (ros2/rmw#372): sent again with the same id, as WorkerLink does
            future, retry_at = client.call_async(request), time.monotonic() + wait
            while not future.done() and time.monotonic() < min(retry_at, deadline):
                self.link.executor.spin_once(timeout_sec=0.05)
            if future.done():
                return future.result()
            client.remove_pending_request(future)
            if time.monotonic() >= deadline:
                raise ServiceError(f'{name}: no answer within {self.link.endpoints.timeout_s} s')
            wait *= 2

    def spin(self, seconds):
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.link.executor.spin_once(timeout_sec=0.05)


def _logs(tmp_path, names):
    return '\n'.join(f'--- {n}.log\n' + (tmp_path / f'{n}.log').read_text()[-3000:] for n in names
                     if (tmp_path / f'{n}.log').exists())


def test_malformed_requests_are_refused_and_change_nothing(tmp_path):
    maze = make_task('maze7', seed=3)
    goal = save_states(tmp_path / 'goal.yaml', [('goal', goal_state(maze))])
    procs = {
        'sim': start_process([SIM, '--ros-args', '-p', 'task:=maze7', '-p', 'seed:=3', '-r', '__ns:=/fzs'],
                             tmp_path / 'sim.log'),
        'driver': start_process([SIM, '--ros-args', '-p', 'task:=maze7', '-p', 'seed:=3', '-r', '__ns:=/fzc/driver'],
                                tmp_path / 'driver.log'),
        'curriculum': start_process([CURRICULUM, '--ros-args', '-r', '__ns:=/fzc', '-p', f'goal_file:={goal}',
                                     '-p', f'driver:={DRIVER}', '-p', f'tendency:={TENDENCY_NODE}',
                                     '-p', 'variant:=plain', '-p', 'phase_size:=4',
                                     '-p', f'max_keyframes:={MAX_KEYFRAMES}', '-p', f'run_dir:={tmp_path / "cur"}'],
                                    tmp_path / 'curriculum.log'),
        'tendency': start_process([TENDENCY, '--ros-args', '-r', '__ns:=/fzt',
                                   '-p', f'task_spec:={SIM_NODE}/task_spec',
                                   '-p', f'curriculum:={CURRICULUM_NODE}', '-p', f'run_dir:={tmp_path / "tn"}',
                                   '-p', f'max_request_observations:={MAX_REQUEST_OBSERVATIONS}'],
                                  tmp_path / 'tendency.log'),
    }
    client = Client()
    try:
        statuses = []
        qos = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE)
        client.link.node.create_subscription(PhaseStatus, f'{CURRICULUM_NODE}/phase_status', statuses.append, qos)

        def wait_status(predicate, what, timeout=30.0):
            deadline = time.monotonic() + timeout
            while not (statuses and predicate(statuses[-1])):
                assert time.monotonic() < deadline, f'{what}; last status: {statuses[-1:]}'
                client.link.executor.spin_once(timeout_sec=0.05)
            return statuses[-1]

        # ------------------------------------------------------------------ before the fuzz
        status = wait_status(lambda s: s.state == 'training', 'the curriculum never started phase 1', timeout=45)
        phase = status.phase_index
        tickets = [client.call('curriculum/sample', SampleStart.Request(worker_id='fuzz')) for _ in range(3)]
        assert all(t.success and t.phase_index == phase for t in tickets), tickets
        reported, open_ticket, closing = tickets
        report_id = 0x5EED_0001
        first = {('curriculum/report', report_id): client.call('curriculum/report', ReportOutcome.Request(
            start_id=reported.start_id, phase_index=reported.phase_index, success=False), report_id)}
        assert first['curriculum/report', report_id].success
        base = wait_status(lambda s: s.iterations == 1, 'the valid report was not counted')

        reset_id = 0x5EED_0002
        first['sim/reset', reset_id] = client.call('sim/reset', Reset.Request(use_seed=True, seed=1), reset_id)
        assert first['sim/reset', reset_id].success
        assert client.call('sim/step', Step.Request(action=Action(discrete=2))).success  # not the task start
        baseline = client.call('sim/get_state', GetState.Request())
        assert baseline.success
        baseline = state_key(baseline.state)

        # the tendency node follows the curriculum's phase (a probe for a far phase names the one it follows)
        deadline = time.monotonic() + 30
        while True:
            probe = client.call('tendency/submit', SubmitEpisodes.Request(episodes=[LabelledEpisode(
                phase_index=10 ** 6, observations=[mono8_observation(OBS_SHAPE)])]))
            if f'in phase {phase} (training)' in probe.message:
                break
            assert time.monotonic() < deadline, probe.message
            client.spin(0.1)
        hint_batch = EvaluateTendency.Request(observations=[mono8_observation(OBS_SHAPE, v) for v in range(5)])
        hints_before = client.call('tendency/evaluate', hint_batch)
        assert hints_before.success

        walls = [(r, c) for r in range(maze.n) for c in range(maze.n) if maze.grid[r, c] == WALL]
        free = [(r, c) for r in range(maze.n) for c in range(maze.n) if maze.grid[r, c] == FREE]
        ctx = Context(walls=walls, free=free, maze_size=maze.n, max_steps=maze.max_steps, obs_shape=OBS_SHAPE,
                      max_request_observations=MAX_REQUEST_OBSERVATIONS, max_keyframes=MAX_KEYFRAMES, phase=phase,
                      reset_id=reset_id, report_id=report_id,
                      reported_ticket=(reported.start_id, reported.phase_index),
                      open_ticket=(open_ticket.start_id, open_ticket.phase_index),
                      keyframe_template=state_to_msg(maze.cell_state(6, 1)))
        cases = fuzz_cases(SEED, ctx)

        # ------------------------------------------------------------------ the fuzz
        problems, counts, refused_expected = [], {}, 0
        started = time.monotonic()
        for n, case in enumerate(cases):
            where = f'case {n} (seed {SEED}) {case.service}: {case.label}'
            counts[case.service] = counts.get(case.service, 0) + 1
            try:
                r = client.call(case.service, case.request, case.request_id)
            except ServiceError as exc:
                dead = {k: p.returncode for k, p in procs.items() if p.poll() is not None}
                pytest.fail(f'{where}: no answer ({exc}); nodes gone: {dead}\n{_logs(tmp_path, procs)}')
            refused_expected += case.refused_outcomes
            if VERBOSE:
                print(f'{n:3d} {case.service} | {case.label[:60]} | {r.success} | {r.message[:150]!r}')
            message = r.message
            if len(message) > MESSAGE_LIMIT:
                problems.append(f'{where}: message of {len(message)} characters: {message[:200]!r}...')
            if case.expect == 'refuse':
                if r.success:
                    problems.append(f'{where}: success == True ({message[:200]!r})')
                elif not message.strip():
                    problems.append(f'{where}: refused with an empty message')
            elif case.expect == 'accept':
                if not r.success:
                    problems.append(f'{where}: a valid request refused: {message[:200]!r}')
                if case.service == 'sim/get_state' and state_key(r.state) != baseline:
                    problems.append(f'{where}: the state changed before this: {list(r.state.extra_values)}')
            else:  # 'cached': the first answer to this request_id again
                key = (case.service, case.request_id)
                if key not in first:
                    first[key] = r
                    if r.success:
                        problems.append(f'{where}: the request whose id is replayed was taken: {message[:200]!r}')
                else:
                    want = first[key]
                    if (r.success, r.message) != (want.success, want.message) or (
                            case.service == 'sim/reset' and state_key(r.state) != state_key(want.state)):
                        problems.append(f'{where}: not the first answer to request_id {case.request_id}: '
                                        f'{(r.success, message[:120])} vs {(want.success, want.message[:120])}')
            if case.expect == 'refuse' and case.request_id is not None and (case.service, case.request_id) \
                    not in first:
                first[case.service, case.request_id] = r  # a refusal whose id later cases replay
            if case.service in ('sim/step', 'sim/set_state', 'sim/reset'):
                now = client.call('sim/get_state', GetState.Request())
                if state_key(now.state) != baseline:
                    problems.append(f'{where}: changed the sim state to {list(now.state.extra_values)}')
                    baseline = state_key(now.state)  # report each change once
        elapsed = time.monotonic() - started
        print(f'\nfuzz seed {SEED}: {len(cases)} requests in {elapsed:.1f} s: {dict(sorted(counts.items()))}; '
              f'link retries {client.link.retries}')

        # ------------------------------------------------------------------ after the fuzz: up, and unchanged
        dead = {k: p.returncode for k, p in procs.items() if p.poll() is not None}
        assert not dead, f'nodes died: {dead}\n{_logs(tmp_path, procs)}'
        assert not problems, f'{len(problems)} of {len(cases)} requests answered wrongly:\n' + '\n'.join(problems)

        after = client.call('sim/get_state', GetState.Request())
        assert after.success and state_key(after.state) == baseline
        hints_after = client.call('tendency/evaluate', hint_batch)
        assert list(hints_after.probabilities) == list(hints_before.probabilities)
        assert list(hints_after.hints) == list(hints_before.hints)
        episode = LabelledEpisode(phase_index=phase, start_id=closing.start_id, success=False,
                                  observations=[mono8_observation(OBS_SHAPE, v % 5) for v in range(7)])
        stored = client.call('tendency/submit', SubmitEpisodes.Request(episodes=[episode]))
        assert stored.success and stored.stored_observations == 7, stored  # nothing of the fuzz was held

        # one valid report last: the status it publishes shows both counters, whenever the node publishes refusals
        assert client.call('curriculum/report', ReportOutcome.Request(
            start_id=closing.start_id, phase_index=closing.phase_index, success=False)).success
        final = wait_status(lambda s: s.iterations >= base.iterations + 1, 'the closing report was not counted')
        assert (final.phase_index, final.state) == (base.phase_index, base.state)
        assert final.iterations == base.iterations + 1, 'a fuzz report was counted as an episode'
        assert final.refused_outcomes == base.refused_outcomes + refused_expected, (
            final.refused_outcomes, base.refused_outcomes, refused_expected)
        dead = {k: p.returncode for k, p in procs.items() if p.poll() is not None}
        assert not dead, f'nodes died: {dead}\n{_logs(tmp_path, procs)}'
    finally:
        client.link.close()
        codes = {name: stop_process(p) for name, p in procs.items()}
    assert all(code == 0 for code in codes.values()), f'{codes}\n{_logs(tmp_path, procs)}'


def test_maze_codes_outside_0_to_4_are_refused(tmp_path):
    """A Maze-code image (mono8: 0 free, 1 wall, 2 exit, 3 agent, 4 outside) with any other value is malformed;
    the node one-hots the codes, so such a cell becomes an all-zero input and the request is answered (and such an
    episode would be stored as training data). Standalone node (no curriculum): phase 1 is taken."""
    proc = start_process([TENDENCY, '--ros-args', '-r', '__ns:=/fzm', '-p', 'curriculum:=""', '-p', "task_spec:=''",
                          '-p', 'obs_shape:=[9, 9]', '-p', 'encoding:=mono8',
                          '-p', f'run_dir:={tmp_path / "tn"}'], tmp_path / 'tendency.log')
    link = WorkerLink(0, Endpoints(timeout_s=30.0, retry_after_s=2.0), node_name='fuzz_codes_client')
    try:
        bad = mono8_observation(OBS_SHAPE)
        bad.image.data = bytes([0, 1, 2, 3, 4, 5, 200, 255, 0]) * 9
        evaluated = link.call(EvaluateTendency, '/fzm/tendency_node/evaluate',
                              EvaluateTendency.Request(observations=[bad]))
        stored = link.call(SubmitEpisodes, '/fzm/tendency_node/submit', SubmitEpisodes.Request(
            episodes=[LabelledEpisode(phase_index=1, success=True, observations=[bad] * 3)]))
        assert proc.poll() is None
        assert not evaluated.success and not stored.success, (evaluated.message, stored.stored_observations)
        assert 'Maze code 255' in evaluated.message and 'Maze code 255' in stored.message
    finally:
        link.close()
        assert stop_process(proc) == 0, (tmp_path / 'tendency.log').read_text()[-2000:]
