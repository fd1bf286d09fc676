"""The task spec declared once: sim_node latches its task's trl_msgs/TaskSpec on ~/task_spec, the policy,
tendency and curriculum nodes take their action count, step limit, observation shape and encodings from it, and
each refuses to start (exit 2, one line naming the parameter and both values) when one set by hand differs."""
import subprocess
import time

import pytest

from helpers.ros_proc import REPO, ros_client, start_process, stop_process
from trl_common.ros.task_spec import receive_task_spec

pytestmark = pytest.mark.ros
LIB = REPO / 'ros2_ws/install'
SIM = str(LIB / 'trl_sim/lib/trl_sim/sim_node')
NODES = {name: str(LIB / f'trl_learning/lib/trl_learning/{name}') for name in
         ('policy_node', 'tendency_node', 'curriculum_node')}
DRIVER = '/ts/w0/sim_node'


@pytest.fixture(scope='module')
def sim(tmp_path_factory):
    log = tmp_path_factory.mktemp('sim') / 'sim.log'
    proc = start_process([SIM, '--ros-args', '-p', 'task:=maze7', '-p', 'seed:=3', '-p', 'max_steps:=77',
                          '-r', '__ns:=/ts/w0'], log)
    yield
    assert stop_process(proc) == 0, log.read_text()


def _goal(tmp_path):
    goal = tmp_path / 'goal.yaml'
    goal.write_text('- name: goal\n  extras: {row: 5, col: 5}\n')
    return goal


def test_sim_node_latches_its_tasks_spec(sim):
    with ros_client('task_spec_reader') as (node, executor):
        spec = receive_task_spec(node, executor, f'{DRIVER}/task_spec', 30.0)
    assert spec.name == 'maze7' and spec.num_actions == 4 and len(spec.action_names) == 4
    assert spec.observation_shape == (9, 9) and spec.image_encoding == 'mono8'
    assert spec.observation_encoding == 'maze_codes' and spec.max_steps == 77  # the sim's max_steps parameter
    assert spec.episode_counters == ('steps',)


@pytest.mark.parametrize('node,params,needle', [
    ('curriculum_node', ['-p', f'driver:={DRIVER}', '-p', 'num_actions:=5', '-p', 'GOAL'],
     f'parameter num_actions = 5, but the task maze7 of {DRIVER}/task_spec has num_actions = 4'),
    ('curriculum_node', ['-p', f'driver:={DRIVER}', '-p', 'episode_counters:=[elapsed]', '-p', 'GOAL'],
     f"parameter episode_counters = ['elapsed'], but the task maze7 of {DRIVER}/task_spec has episode_counters = "
     f"['steps']"),
    ('tendency_node', ['-p', f'task_spec:={DRIVER}/task_spec', '-p', 'obs_shape:=[64, 64]'],
     f'parameter obs_shape = [64, 64], but the task maze7 of {DRIVER}/task_spec has observation_shape = [9, 9]'),
    ('tendency_node', ['-p', f'task_spec:={DRIVER}/task_spec', '-p', 'encoding:=rgb8'],
     "parameter encoding = 'rgb8', but the task maze7"),
    ('policy_node', ['-p', 'sim_node_format:=/ts/w{worker}/sim_node', '-p', "curriculum:=''",
                     '-p', 'a3c.observation_encoding:=rgb8'],
     "parameter a3c.observation_encoding = 'rgb8', but the task maze7"),
    ('policy_node', ['-p', 'sim_node_format:=/ts/w{worker}/sim_node', '-p', "curriculum:=''",
                     '-p', 'max_episode_steps:=100'],
     'parameter max_episode_steps = 100, but the task maze7 of /ts/w0/sim_node/task_spec has max_steps = 77'),
    ('policy_node', ['-p', 'sim_node_format:=/ts/w{worker}/sim_node', '-p', "curriculum:=''", '-p', 'a3c.workers:=1',
                     '-p', 'progress_extra:=distance', '-p', 'progress_to:=10.0'],
     "parameter progress_extra = 'distance': not an extra of /ts/w0/sim_node's states ['row', 'col', 'steps']"),
])
def test_a_node_that_cannot_serve_the_drivers_task_refuses_to_start_naming_the_field(sim, tmp_path, node, params,
                                                                                     needle):
    params = [f'goal_file:={_goal(tmp_path)}' if p == 'GOAL' else p for p in params]
    out = subprocess.run([NODES[node], '--ros-args', '-r', '__ns:=/ts', *params], capture_output=True, text=True,
                         timeout=90)
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert out.returncode == 2 and len(lines) == 1 and needle in lines[0], out.stderr


def test_without_a_driver_the_wait_for_the_spec_ends_naming_the_topic(tmp_path):
    out = subprocess.run([NODES['curriculum_node'], '--ros-args', '-p', 'driver:=/nobody/sim_node',
                          '-p', f'goal_file:={_goal(tmp_path)}', '-p', 'service_timeout_s:=1.0',
                          '-p', 'service_retry_s:=0.5'], capture_output=True, text=True, timeout=60)
    assert out.returncode == 1, out.stderr
    assert '/nobody/sim_node/task_spec: no task spec within 1.0 s' in out.stderr


def test_a_malformed_spec_from_a_driver_is_refused_naming_the_topic_and_the_field(tmp_path):
    """A driver's spec is input like any other: one whose fields disagree stops the node at start (exit 2)."""
    from trl_common.ros.task_spec import qos
    from trl_msgs.msg import TaskSpec as TaskSpecMsg
    with ros_client('bad_driver') as (node, executor):
        pub = node.create_publisher(TaskSpecMsg, '/bad/sim_node/task_spec', qos())
        pub.publish(TaskSpecMsg(name='robot', num_actions=0, observation_shape=[9, 9], image_encoding='mono8',
                                observation_encoding='maze_codes', max_steps=10))
        proc = subprocess.Popen([NODES['curriculum_node'], '--ros-args', '-p', 'driver:=/bad/sim_node',
                                 '-p', f'goal_file:={_goal(tmp_path)}'], stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 60
        while proc.poll() is None and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)  # the publisher answers the late subscriber
        if proc.poll() is None:
            proc.kill()
        err = proc.communicate()[1]
    assert proc.returncode == 2, err
    assert '/bad/sim_node/task_spec: task spec robot: num_actions = 0 with 0 action names' in err
