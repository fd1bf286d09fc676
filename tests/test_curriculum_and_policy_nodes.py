"""curriculum_node and policy_node as processes: malformed requests get errors while the node stays up, the
phase status is latched (transient local), and invalid parameters or run files stop a node at once with one
line naming them."""
import subprocess
import time

import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from trl_msgs.msg import KeyframeSet, PhaseStatus
from trl_msgs.srv import ReportOutcome, SampleStart, SetKeyframes

from helpers.ros_proc import REPO, call_service, ros_client, start_process, stop_process
from trl_sim.goals import goal_state
from trl_common.ros.convert import state_to_msg
from trl_common.state_files import save_states
from trl_sim.tasks import make_task

pytestmark = pytest.mark.ros
LIB = REPO / 'ros2_ws/install'
SIM = str(LIB / 'trl_sim/lib/trl_sim/sim_node')
CURRICULUM = str(LIB / 'trl_learning/lib/trl_learning/curriculum_node')
POLICY = str(LIB / 'trl_learning/lib/trl_learning/policy_node')


def _goal(tmp_path):
    return save_states(tmp_path / 'goal.yaml', [('goal', goal_state(make_task('maze7', seed=3)))])


def test_curriculum_services_refuse_bad_requests_and_stay_up(tmp_path):
    sim = start_process([SIM, '--ros-args', '-p', 'task:=maze7', '-p', 'seed:=3', '-r', '__ns:=/cn/curriculum'],
                        tmp_path / 'sim.log')
    node = start_process([CURRICULUM, '--ros-args', '-r', '__ns:=/cn', '-p', f'goal_file:={_goal(tmp_path)}',
                          '-p', 'driver:=/cn/curriculum/sim_node', '-p', 'variant:=plain', '-p', 'phase_size:=4',
                          '-p', 'max_keyframes:=3',
                          '-p', f'run_dir:={tmp_path / "run"}'], tmp_path / 'curriculum.log')
    try:
        with ros_client('cn_client') as (client_node, executor):
            sample = client_node.create_client(SampleStart, '/cn/curriculum_node/sample_start')
            report = client_node.create_client(ReportOutcome, '/cn/curriculum_node/report_outcome')
            keys = client_node.create_client(SetKeyframes, '/cn/curriculum_node/set_keyframes')
            assert all(c.wait_for_service(timeout_sec=30) for c in (sample, report, keys))

            def call(client, request):
                return call_service(client_node, executor, client, request)
            deadline = time.monotonic() + 30
            ticket = call(sample, SampleStart.Request(worker_id='t'))
            while not ticket.success and time.monotonic() < deadline:  # the loop publishes phase 1 first
                time.sleep(0.1)
                ticket = call(sample, SampleStart.Request(worker_id='t'))
            assert ticket.success and ticket.phase_index == 1 and list(ticket.state.extra_names)[:2] == ['row', 'col']

            bad = [(report, ReportOutcome.Request(start_id=999 << 16, phase_index=1), 'never handed out'),
                   (report, ReportOutcome.Request(start_id=ticket.start_id, phase_index=7), 'phase_index 7'),
                   (keys, SetKeyframes.Request(keyframes=KeyframeSet(names=['a', 'b'])), '2 names for 0'),
                   (keys, SetKeyframes.Request(keyframes=KeyframeSet(keyframes=[state_to_msg(
                       make_task('grasp').get_state())])), 'keyframe 0: joints')]
            nan_state = state_to_msg(make_task('maze7', seed=3).get_state())
            nan_state.extra_values = [float('nan'), 3.0, 0.0]
            bad.append((keys, SetKeyframes.Request(keyframes=KeyframeSet(keyframes=[nan_state])), 'not a finite'))
            good = state_to_msg(make_task('maze7', seed=3).cell_state(6, 1))
            wall = state_to_msg(make_task('maze7', seed=3).cell_state(6, 1))
            wall.extra_values = [-5.0, 0.0, 0.0]  # well-formed, but off the maze: the driver cannot place it
            bad.append((keys, SetKeyframes.Request(keyframes=KeyframeSet(keyframes=[good, wall])),
                        'keyframe 1: the driver refuses it'))
            bad.append((keys, SetKeyframes.Request(keyframes=KeyframeSet(keyframes=[good] * 4)), 'at most 3'))
            for client, request, needle in bad:
                response = call(client, request)
                assert not response.success and needle in response.message, (needle, response.message)
            counted = call(report, ReportOutcome.Request(start_id=ticket.start_id, phase_index=1, success=True))
            assert counted.success
            again = call(report, ReportOutcome.Request(start_id=ticket.start_id, phase_index=1, success=True))
            assert not again.success and 'reported already' in again.message  # a replay counts once
            ok = call(keys, SetKeyframes.Request(keyframes=KeyframeSet(names=['near'], keyframes=[good])))
            assert ok.success and 'next phase' in ok.message

            # a late subscriber still gets the latest status (transient local)
            qos = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                             reliability=ReliabilityPolicy.RELIABLE)
            got = []
            client_node.create_subscription(PhaseStatus, '/cn/curriculum_node/phase_status', got.append, qos)
            deadline = time.monotonic() + 20
            while not got and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.1)
            assert got and got[-1].state == 'training' and got[-1].phase_index == 1 and got[-1].k == 4
            assert got[-1].iterations == 1 and got[-1].refused_outcomes == 3  # made-up, wrong phase, replay
            assert node.poll() is None
    finally:
        assert stop_process(node) == 0, (tmp_path / 'curriculum.log').read_text()[-2000:]
        stop_process(sim)
    assert (tmp_path / 'run' / 'status.json').is_file() and (tmp_path / 'run' / 'phase_states.csv').is_file()


def test_a_candidates_tickets_carry_candidate_max_steps_and_phase_tickets_do_not(tmp_path):
    """Through the node and a policy worker's start source: phase 1's tickets say max_steps 0 (the task's limit);
    once phase 1 is mastered (every ticket reported a success), Alg. 2 measures candidates, and their tickets
    carry candidate_max_steps, which the worker's episode then takes as its step limit (once per ticket)."""
    from trl_learning.endpoints import Endpoints
    from trl_learning.ros import workers
    sim = start_process([SIM, '--ros-args', '-p', 'task:=maze7', '-p', 'seed:=3', '-r', '__ns:=/cap/curriculum'],
                        tmp_path / 'sim.log')
    node = start_process([CURRICULUM, '--ros-args', '-r', '__ns:=/cap', '-p', f'goal_file:={_goal(tmp_path)}',
                          '-p', 'driver:=/cap/curriculum/sim_node', '-p', 'variant:=plain', '-p', 'phase_size:=4',
                          '-p', 'success_rollouts:=2', '-p', 'candidate_max_steps:=9'], tmp_path / 'curriculum.log')
    endpoints = Endpoints(curriculum='/cap/curriculum_node', tendency='')
    source = workers.CurriculumStartSource(endpoints)
    link = workers.link(0, endpoints)  # what the env factory opens in a worker process
    try:
        limits = {}  # phase_index -> the step limits the worker's episodes got
        deadline = time.monotonic() + 90
        while 9 not in limits.get(2, set()) and time.monotonic() < deadline:
            ticket = source.sample(None)  # waits while there is no start
            start_id, phase = ticket.start_id, ticket.phase_index
            limits.setdefault(phase, set()).add(ticket.max_steps)
            # (a report can be stale: the start set changed since the ticket, as for a real worker)
            link.call(ReportOutcome, '/cap/curriculum_node/report_outcome', ReportOutcome.Request(
                start_id=start_id, phase_index=phase, success=True, steps=3))
        assert node.poll() is None
    finally:
        link.close()
        workers._LINK = None
        assert stop_process(node) == 0, (tmp_path / 'curriculum.log').read_text()[-2000:]
        stop_process(sim)
    # phase 1's own starts: the task's limit; tickets of phase 2 in the making: the candidate's (9) and, for the
    # lanes that got P_1's idle starts meanwhile, 0
    assert limits.get(1) == {0} and 9 in limits.get(2, set()), limits


# What only a started node can show: the one-line exit 2 itself, a type that does not coerce, a parameter the node
# does not have (the reward constants belong to the policy node), a prefixed A3C field. Every other refusal is a
# config check, tested without ROS in trl_learning/test/test_node_configs.py.
@pytest.mark.parametrize('exe,params,needle', [
    (CURRICULUM, [], 'parameter goal_file: required'),
    (CURRICULUM, ['-p', 'GOAL', '-p', 'success_lower:=0.95'], 'parameter success_lower (alpha = 0.95)'),
    (CURRICULUM, ['-p', 'GOAL', '-p', 'phase_size:=zero'], 'parameter phase_size'),
    (CURRICULUM, ['-p', 'GOAL', '-p', 'tendency_scale:=0.5'],
     'curriculum_node has no parameter tendency_scale (set it on the policy_node)'),
    (CURRICULUM, ['-p', 'GOAL', '-p', 'phase_sise:=4'], 'curriculum_node has no parameter phase_sise'),
    (POLICY, ['-p', 'a3c.device:=gpu'], "parameter a3c.device = 'gpu': must be 'auto', 'cpu', 'cuda' or 'cuda:N'"),
    (POLICY, ['-p', 'a3c.envs_per_worker:=0'], 'parameter a3c.envs_per_worker = 0: must be an integer >= 1'),
    (POLICY, ['-p', 'num_actions:=four'], 'parameter num_actions'),
    (POLICY, ['-p', 'mode:=eval'], 'parameter run_dir: mode eval needs'),
])
def test_invalid_parameters_exit_at_once_with_one_line(tmp_path, exe, params, needle):
    params = [f'goal_file:={_goal(tmp_path)}' if p == 'GOAL' else p for p in params]
    out = subprocess.run([exe, '--ros-args', *params], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2, out.stdout + out.stderr
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and needle in lines[0], out.stderr


def test_a_corrupt_resume_file_is_named(tmp_path):
    run = tmp_path / 'run'
    run.mkdir()
    (run / 'curriculum.json').write_text('{"format": "trl-curriculum-resume/1", "status": ')
    out = subprocess.run([CURRICULUM, '--ros-args', '-p', f'goal_file:={_goal(tmp_path)}', '-p', f'run_dir:={run}'],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and 'curriculum.json: cannot resume from it' in out.stderr
    (run / 'policy.pt').write_bytes(b'garbage')
    out = subprocess.run([POLICY, '--ros-args', '-p', f'run_dir:={run}', '-p', 'mode:=eval',
                          '-p', 'service_timeout_s:=2'], capture_output=True, text=True, timeout=60)
    # no sim node to evaluate on: exit 1 with one line naming what it waited for, not a hang or a traceback
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert out.returncode == 1 and len(lines) == 1, out.stderr
    assert '/trl/worker0/sim_node/task_spec: no task spec within 2.0 s' in lines[0], out.stderr


def test_a_demonstration_state_the_driver_refuses_stops_the_policy_node_naming_it(tmp_path):
    """A baseline's demonstration is placed on the driver at the policy node's start: a state the sim node
    refuses (a wall cell of the maze) ends the node with exit 2 and one line naming the file and the state,
    before any worker starts."""
    from trl_sim.maze import demonstration
    maze = make_task('maze7', seed=3)
    wall = next((r, c) for r in range(7) for c in range(7) if maze.grid[r, c] != 0)
    folder = tmp_path / 'demonstrations'
    save_states(folder / '0.yaml', demonstration(maze)[:3] + [('into the wall', maze.cell_state(*wall))])
    sim = start_process([SIM, '--ros-args', '-p', 'task:=maze7', '-p', 'seed:=3', '-r', '__ns:=/dn/worker0'],
                        tmp_path / 'sim.log')
    try:
        out = subprocess.run([POLICY, '--ros-args', '-r', '__ns:=/dn',
                              '-p', 'sim_node_format:=/dn/worker{worker}/sim_node',
                              '-p', 'a3c.workers:=1', '-p', "curriculum:=''", '-p', 'variant:=plain',
                              '-p', 'baseline:=data_efficient', '-p', f'demonstration_dir:={folder}',
                              '-p', f'run_dir:={tmp_path / "run"}'], capture_output=True, text=True, timeout=90)
    finally:
        stop_process(sim)
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert out.returncode == 2 and len(lines) == 1, out.stdout + out.stderr
    assert f'{folder / "0.yaml"}: demonstration state 3 (into the wall): refused by /dn/worker0/sim_node' in lines[0]
    assert f'cell [{wall[0]}, {wall[1]}] is a wall' in lines[0]
    assert not (tmp_path / 'run' / 'metrics.csv').exists()
