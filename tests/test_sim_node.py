"""sim_node over real ROS from another process: every service, bad input answered while the node stays up,
images published, two nodes side by side under namespaces, invalid parameters exit at once."""
import math
import subprocess

import numpy as np
import pytest
from sensor_msgs.msg import Image
from trl_msgs.msg import Action
from trl_msgs.srv import GetState, Reset, SetState, Step

import time

from helpers.ros_proc import REPO, call_service, ros_client, start_process, stop_process
from trl_common.ros.convert import image_from_msg

pytestmark = pytest.mark.ros
SIM = str(REPO / 'ros2_ws/install/trl_sim/lib/trl_sim/sim_node')


@pytest.fixture
def ros(tmp_path):
    """Two sim nodes (maze7 under /w0, maze40 under /w1) and a client node in this process."""
    procs = [start_process([SIM, '--ros-args', '-p', f'task:={task}', '-p', 'seed:=3', '-r', f'__ns:=/{ns}'],
                           tmp_path / f'{ns}.log') for ns, task in (('w0', 'maze7'), ('w1', 'maze40'))]
    try:
        with ros_client('sim_test_client') as (node, executor):  # the node is destroyed before its context
            clients = {}
            for ns in ('w0', 'w1'):
                for name, srv in (('reset', Reset), ('step', Step), ('set_state', SetState),
                                  ('get_state', GetState)):
                    client = node.create_client(srv, f'/{ns}/sim_node/{name}')
                    assert client.wait_for_service(timeout_sec=30.0), (tmp_path / f'{ns}.log').read_text()
                    clients[ns, name] = client

            def call(ns, name, request):
                return call_service(node, executor, clients[ns, name], request)
            yield call, node, executor, procs
    finally:
        for p, ns in zip(procs, ('w0', 'w1')):
            assert stop_process(p) == 0, (tmp_path / f'{ns}.log').read_text()


def _step(action):
    return Step.Request(action=Action(discrete=action))


def test_every_service_and_bad_input(ros):
    call, node, executor, procs = ros
    reset = call('w0', 'reset', Reset.Request(use_seed=True, seed=1))
    assert reset.success and reset.observation.image.encoding == 'mono8'
    assert (reset.observation.image.height, reset.observation.image.width) == (9, 9)
    assert list(reset.state.extra_names) == ['row', 'col', 'steps']

    moved = call('w0', 'step', _step(2))
    assert moved.success and not moved.terminated and not moved.truncated
    assert list(moved.reward.names) == ['task'] and moved.reward.total == 0.0

    state = call('w0', 'get_state', GetState.Request()).state
    before = image_from_msg(moved.observation.image)

    bad_requests = [
        ('step', _step(7), 'out of range'),
        ('step', _step(-1), 'out of range'),
        ('step', Step.Request(action=Action(continuous=[0.1])), 'discrete actions'),
    ]
    for extras, needle in (([math.nan, 3.0], 'not a finite number'), ([0.0], '2 extra names but 1 values'),
                           ([1.0, 1.0], 'is a wall'), ([99.0, 3.0], 'outside the 7 x 7 maze')):
        bad = SetState.Request()
        bad.state.extra_names, bad.state.extra_values = ['row', 'col'], extras
        bad_requests.append(('set_state', bad, needle))
    unknown = SetState.Request()
    unknown.state.joints.name, unknown.state.joints.position = ['shoulder_pan_joint'], [0.0]
    bad_requests.append(('set_state', unknown, 'no joints or objects'))
    for name, request, needle in bad_requests:
        response = call('w0', name, request)
        assert not response.success and needle in response.message, (name, response.message)
    assert all(p.poll() is None for p in procs)  # still up

    after = call('w0', 'get_state', GetState.Request()).state
    assert list(after.extra_values) == list(state.extra_values)  # refused requests changed nothing

    # get_state -> set_state reproduces the observation bit for bit
    call('w0', 'step', _step(1))
    restored = call('w0', 'set_state', SetState.Request(state=state))
    assert restored.success and np.array_equal(image_from_msg(restored.observation.image), before)


def test_nodes_side_by_side_are_independent(ros):
    call, *_ = ros
    a = call('w0', 'reset', Reset.Request())
    b = call('w1', 'reset', Reset.Request())
    assert a.state.extra_values[1] == 3.0 and b.state.extra_values[1] == 20.0  # start [0, N // 2]
    call('w1', 'step', _step(1))
    assert list(call('w0', 'get_state', GetState.Request()).state.extra_values) == list(a.state.extra_values)


def test_images_are_published(ros):
    call, node, executor, _ = ros
    got = []
    from rclpy.qos import qos_profile_sensor_data  # what the images offer (best effort)
    node.create_subscription(Image, '/w0/sim_node/image_raw', got.append, qos_profile_sensor_data)
    for _ in range(50):
        call('w0', 'step', _step(2))
        executor.spin_once(timeout_sec=0.05)
        if got:
            break
    assert got and got[-1].encoding == 'mono8' and got[-1].width == 9
    # a maze advertises what it publishes: no camera_info (no camera model), no joint_states (no joints)
    topics = _advertised(node, executor, '/w0', '/w0/sim_node/image_raw')
    assert '/w0/sim_node/task_spec' in topics
    assert '/w0/sim_node/camera_info' not in topics and '/w0/joint_states' not in topics


def _advertised(node, executor, namespace, expected, timeout=10.0):
    """The topics sim_node in `namespace` publishes, once the graph shows `expected` among them."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            topics = {name for name, _ in node.get_publisher_names_and_types_by_node('sim_node', namespace)}
        except Exception:  # not discovered yet
            topics = set()
        if expected in topics or time.monotonic() > deadline:
            return topics
        executor.spin_once(timeout_sec=0.1)


# the one-line exit 2 of a started node (the config's other refusals: trl_sim/test/test_sim_config.py)
@pytest.mark.parametrize('param,needle', [('task:=mazy', "unknown task 'mazy'; known tasks: maze7"),
                                          ('rate_hz:=-1.0', 'parameter rate_hz'),
                                          ('envs:=0', 'parameter envs = 0: must be >= 1')])
def test_invalid_parameter_exits_at_once_naming_it(param, needle):
    out = subprocess.run([SIM, '--ros-args', '-p', param], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and needle in out.stderr


def test_free_run_steps_from_the_action_topic(tmp_path):
    proc = start_process([SIM, '--ros-args', '-p', 'task:=maze7', '-p', 'mode:=free_run', '-p', 'rate_hz:=50.0',
                          '-r', '__ns:=/fr'], tmp_path / 'fr.log')
    try:
        with ros_client('free_run_client') as (node, executor):
            got = []
            from rclpy.qos import qos_profile_sensor_data
            node.create_subscription(Image, '/fr/sim_node/image_raw', got.append, qos_profile_sensor_data)
            pub = node.create_publisher(Action, '/fr/sim_node/action', 10)
            deadline = time.monotonic() + 30
            while len(got) < 5 and time.monotonic() < deadline:
                pub.publish(Action(discrete=2))
                executor.spin_once(timeout_sec=0.05)
        assert len(got) >= 5, (tmp_path / 'fr.log').read_text()
    finally:
        assert stop_process(proc) == 0


def test_a_sim_node_with_three_environments_serves_three_independent_drivers(tmp_path):
    """-p envs:=3: environment k under /<ns>/sim_node/env<k>/ with its own four services, state, reply caches
    and latched task spec (the node latches the spec too); stepping or setting one changes no other."""
    from trl_common.ros.driver_client import DriverClient, DriverRefused
    from trl_common.ros.service_link import ServiceLink
    from trl_common.ros.task_spec import receive_task_spec
    proc = start_process([SIM, '--ros-args', '-p', 'task:=maze7', '-p', 'seed:=3', '-p', 'envs:=3',
                          '-r', '__ns:=/multi'], tmp_path / 'multi.log')
    link = ServiceLink('multi_env_client', timeout_s=30.0)
    try:
        envs = [DriverClient(link, f'/multi/sim_node/env{k}') for k in range(3)]

        def where(k):
            return list(envs[k].get_state().state.extra_values)  # row, col, steps
        starts = [env.reset() for env in envs]
        assert [list(s.state.extra_values) for s in starts] == [[0.0, 3.0, 0.0]] * 3  # one task, one layout
        for _ in range(3):
            envs[1].step(2)
        assert where(1)[2] == 3.0 and where(0) == where(2) == [0.0, 3.0, 0.0]
        envs[2].set_state(envs[1].get_state().state)
        assert where(2) == where(1) and where(0) == [0.0, 3.0, 0.0]
        with pytest.raises(DriverRefused, match=r'^/multi/sim_node/env0/step refused: action 7 out of range'):
            envs[0].step(7)
        # one request_id sent to two environments: each acts on it (a reply cache per environment)
        request = _step(2)
        request.request_id = 12345
        for k in (0, 2):
            client = link.client(Step, f'/multi/sim_node/env{k}/step')
            assert call_service(link.node, link.executor, client, request).success
        assert where(0)[2] == 1.0 and where(2)[2] == 4.0 and where(1)[2] == 3.0
        for topic in ('/multi/sim_node/env2/task_spec', '/multi/sim_node/task_spec'):
            spec = receive_task_spec(link.node, link.executor, topic, 30.0)
            assert (spec.name, spec.num_actions, spec.observation_shape) == ('maze7', 4, (9, 9)), topic
        services = {name for name, _ in link.node.get_service_names_and_types() if name.startswith('/multi/')}
        four = ('reset', 'step', 'set_state', 'get_state')
        assert {f'/multi/sim_node/env{k}/{s}' for k in range(3) for s in four} <= services
        assert '/multi/sim_node/step' not in services  # with envs > 1 the node's own name is no driver
        assert '/multi/sim_node/step_batch' in services  # but it steps its environments in one call
    finally:
        link.close()
        assert stop_process(proc) == 0, (tmp_path / 'multi.log').read_text()


def test_step_batch_steps_the_named_environments_once_and_refuses_a_bad_batch_whole(tmp_path):
    """-p envs:=3, ~/step_batch: one call steps exactly the environments it names, in its order, and answers what
    single ~/env<k>/step calls on a twin node answer; a repeated request_id is answered from the cache, not
    stepped again; a malformed batch is refused whole, naming the problem, and changes no environment."""
    from trl_msgs.srv import StepBatch
    from trl_common.ros.driver_client import DriverClient
    from trl_common.ros.service_link import ServiceLink
    procs = {ns: start_process([SIM, '--ros-args', '-p', 'task:=maze7', '-p', 'seed:=3', '-p', 'envs:=3',
                                '-r', f'__ns:=/{ns}'], tmp_path / f'{ns}.log') for ns in ('batch', 'twin')}
    link = ServiceLink('step_batch_client', timeout_s=30.0)
    try:
        batch = [DriverClient(link, f'/batch/sim_node/env{k}') for k in range(3)]
        twin = [DriverClient(link, f'/twin/sim_node/env{k}') for k in range(3)]
        for env in batch + twin:
            env.reset()
        client = link.client(StepBatch, '/batch/sim_node/step_batch')
        assert client.wait_for_service(timeout_sec=30.0)

        def states(envs):
            return [list(env.get_state().state.extra_values) for env in envs]  # row, col, steps

        def call(envs, actions, request_id=0):
            actions = [a if isinstance(a, Action) else Action(discrete=a) for a in actions]
            request = StepBatch.Request(envs=envs, actions=actions, request_id=request_id)
            return call_service(link.node, link.executor, client, request)

        def same(got, single):
            assert (image_from_msg(got.observation.image) == image_from_msg(single.observation.image)).all()
            assert (list(got.reward.names), list(got.reward.values)) == (list(single.reward.names),
                                                                         list(single.reward.values))
            assert (got.terminated, got.truncated) == (single.terminated, single.truncated)

        probe = call([], [])
        assert probe.success and probe.environments == 3 and not probe.results  # steps nothing
        assert states(batch) == [[0.0, 3.0, 0.0]] * 3
        for a2, a0 in ((2, 1), (2, 2), (3, 2), (1, 0), (2, 2)):  # env 1 is never named
            answer = call([2, 0], [a2, a0])
            assert answer.success and answer.environments == 3 and len(answer.results) == 2, answer.message
            same(answer.results[0], twin[2].step(a2))
            same(answer.results[1], twin[0].step(a0))
        assert states(batch) == states(twin) and states(batch)[1] == [0.0, 3.0, 0.0]
        assert states(batch)[0][2] == states(batch)[2][2] == 5.0
        first = call([0, 1], [2, 2], request_id=4242)
        stepped = states(batch)
        again = call([0, 1], [2, 2], request_id=4242)  # a retry after a lost reply: answered, not stepped again
        assert again == first and states(batch) == stepped
        assert stepped[0][2] == 6.0 and stepped[1][2] == 1.0
        for envs, actions, needle in (
                ([0, 1], [2], 'step_batch: 2 envs but 1 actions'),
                ([0, 3], [2, 2], 'step_batch: env 3 out of range (this node hosts envs 0 .. 2)'),
                ([1, 0, 1], [2, 2, 2], 'step_batch: env 1 named twice'),
                ([0, 2], [2, 9], 'step_batch: env 2: action 9 out of range'),
                ([2, 1], [1, Action(continuous=[0.5])], 'step_batch: env 1: maze7 takes discrete actions')):
            refused = call(envs, actions, request_id=0)
            assert not refused.success and refused.message.startswith(needle), (needle, refused.message)
            assert not refused.results and states(batch) == stepped, needle  # nothing stepped, not even env 0
        assert batch[1].step(2).success  # the environments still serve their own ~/step
    finally:
        link.close()
        for ns, proc in procs.items():
            assert stop_process(proc) == 0, (tmp_path / f'{ns}.log').read_text()
    assert 'first ~/step_batch served: envs [2, 0]' in (tmp_path / 'batch.log').read_text()


def test_sigterm_stops_the_node_cleanly(tmp_path):
    import signal
    proc = start_process([SIM, '--ros-args', '-p', 'task:=maze7', '-r', '__ns:=/term'], tmp_path / 'term.log')
    with ros_client('term_client') as (node, executor):  # an answer means it spins: its SIGTERM handler is in
        client = node.create_client(GetState, '/term/sim_node/get_state')
        assert client.wait_for_service(timeout_sec=30.0), (tmp_path / 'term.log').read_text()
        assert call_service(node, executor, client, GetState.Request()).success
    assert proc.poll() is None
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=10) == 0, (tmp_path / 'term.log').read_text()


@pytest.mark.parametrize('task,encoding,size,joints', [('grasp', '32FC1', (64, 64), 8),
                                                       ('conveyance', 'rgb8', (64, 64), 6),
                                                       ('pick_and_place', 'rgb8', (32, 160), 3)])
def test_mujoco_tasks_through_sim_node(tmp_path, task, encoding, size, joints):
    from sensor_msgs.msg import JointState
    proc = start_process([SIM, '--ros-args', '-p', f'task:={task}', '-r', '__ns:=/mj'], tmp_path / 'mj.log')
    try:
        with ros_client('mj_client') as (node, executor):
            got = []
            # public (the node's namespace), where robot_state_publisher listens
            node.create_subscription(JointState, '/mj/joint_states', got.append, 10)
            clients = {name: node.create_client(srv, f'/mj/sim_node/{name}')
                       for name, srv in (('reset', Reset), ('step', Step), ('set_state', SetState))}
            assert clients['reset'].wait_for_service(timeout_sec=30.0), (tmp_path / 'mj.log').read_text()
            reset = call_service(node, executor, clients['reset'], Reset.Request(use_seed=True, seed=0))
            assert reset.success and reset.observation.image.encoding == encoding
            assert (reset.observation.image.height, reset.observation.image.width) == size
            image = image_from_msg(reset.observation.image)
            assert np.isfinite(image.astype(float)).all()
            assert len(reset.state.joints.name) == joints and len(reset.state.object_twists) == len(
                reset.state.object_names)
            step = call_service(node, executor, clients['step'], _step(0))
            assert step.success and list(step.reward.names) == ['task']
            import copy
            bad = SetState.Request(state=copy.deepcopy(reset.state))
            bad.state.joints.name = list(bad.state.joints.name[:-1]) + ['no_such_joint']
            refused = call_service(node, executor, clients['set_state'], bad)
            assert not refused.success and "unknown joint ['no_such_joint']" in refused.message
            replay = call_service(node, executor, clients['set_state'], SetState.Request(state=reset.state))
            assert replay.success and np.array_equal(image_from_msg(replay.observation.image), image)
            for _ in range(20):
                executor.spin_once(timeout_sec=0.05)
                if got:
                    break
            assert got and len(got[-1].name) == joints
            topics = _advertised(node, executor, '/mj', '/mj/sim_node/camera_info')
            assert {'/mj/sim_node/camera_info', '/mj/joint_states', '/mj/sim_node/image_raw'} <= topics
    finally:
        assert stop_process(proc) == 0, (tmp_path / 'mj.log').read_text()


def test_mujoco_set_state_refuses_what_the_physics_cannot_take(tmp_path):
    """~/set_state of a MuJoCo task (trl_sim.state_checks): each refusal names the field, the state is unchanged,
    and the next valid set_state is taken."""
    import copy
    from trl_common.ros.convert import state_from_msg
    proc = start_process([SIM, '--ros-args', '-p', 'task:=conveyance', '-r', '__ns:=/mjset'], tmp_path / 'mjset.log')
    try:
        with ros_client('mjset_client') as (node, executor):
            clients = {name: node.create_client(srv, f'/mjset/sim_node/{name}') for name, srv in (
                ('reset', Reset), ('step', Step), ('set_state', SetState), ('get_state', GetState))}
            assert clients['reset'].wait_for_service(timeout_sec=30.0), (tmp_path / 'mjset.log').read_text()

            def call(name, request):
                return call_service(node, executor, clients[name], request)
            assert call('reset', Reset.Request(use_seed=True, seed=0)).success and call('step', _step(0)).success
            state = call('get_state', GetState.Request()).state

            def twice(s):
                s.object_names.append(s.object_names[0])
                s.object_poses.append(copy.deepcopy(s.object_poses[0]))
                s.object_twists.append(copy.deepcopy(s.object_twists[0]))

            def without_steps(s):
                s.extra_names, s.extra_values = list(s.extra_names[:-1]), list(s.extra_values[:-1])
            cases = [(twice, "object_names: object ['ball'] given more than once"),
                     (lambda s: setattr(s.object_poses[0].position, 'z', -0.3), "'ball' reaches 0.3400 m into the"),
                     (lambda s: setattr(s.object_twists[0].linear, 'x', 50.0), "'ball' moves at 50 m/s (object_tw"),
                     (lambda s: setattr(s.object_poses[0].orientation, 'w', 0.5), 'not a unit quaternion'),
                     (without_steps, "extras ['steps'] missing from extra_names"),
                     (lambda s: s.joints.velocity.__setitem__(0, math.nan), 'joint_velocities[0] = nan')]
            for change, needle in cases:
                bad = SetState.Request(state=copy.deepcopy(state))
                change(bad.state)
                response = call('set_state', bad)
                assert not response.success and needle in response.message, (needle, response.message)
            assert state_from_msg(call('get_state', GetState.Request()).state) == state_from_msg(state)
            assert call('set_state', SetState.Request(state=state)).success
            assert call('step', _step(1)).success
    finally:
        assert stop_process(proc) == 0, (tmp_path / 'mjset.log').read_text()


def test_parameters_are_read_only_and_a_set_is_refused_with_the_reason(tmp_path):
    """A node reads its parameters once, at start: `ros2 param set` (the SetParameters service) must be refused,
    not accepted and silently ignored."""
    from rcl_interfaces.msg import Parameter, ParameterValue, ParameterType
    from rcl_interfaces.srv import DescribeParameters, SetParameters
    proc = start_process([SIM, '--ros-args', '-p', 'task:=maze7', '-r', '__ns:=/ro'], tmp_path / 'ro.log')
    try:
        with ros_client('ro_client') as (node, executor):
            setp = node.create_client(SetParameters, '/ro/sim_node/set_parameters')
            describe = node.create_client(DescribeParameters, '/ro/sim_node/describe_parameters')
            assert setp.wait_for_service(timeout_sec=30.0), (tmp_path / 'ro.log').read_text()
            value = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value='maze40')
            result = call_service(node, executor, setp, SetParameters.Request(
                parameters=[Parameter(name='task', value=value)])).results[0]
            assert not result.successful and 'read-only' in result.reason, result
            assert describe.wait_for_service(timeout_sec=30.0)
            [desc] = call_service(node, executor, describe,
                                  DescribeParameters.Request(names=['task'])).descriptors
            assert desc.read_only and desc.description
    finally:
        assert stop_process(proc) == 0
