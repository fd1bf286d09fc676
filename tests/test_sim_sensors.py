"""What ROS tools expect of sim_node's sensors, over real ROS from another process: /clock advances by exactly
the task's control period per lock-step (and stamps follow it under use_sim_time); camera_info carries the
camera's K (trl_sim.camera_model) in the optical frame; /tf and /tf_static give the camera's pose in the world,
equal to MuJoCo's; images offer the sensor-data QoS (a reliable subscriber hears nothing, unless
image_qos:=reliable); use_sim_time with free-run mode is refused. The tf2_msgs type is Jazzy's (type hash)."""
import json
import pathlib
import subprocess

import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image

from helpers.ros_proc import REPO, ros_client, start_process, stop_process
from trl_common.ros.driver_client import DriverClient
from trl_common.ros.service_link import ServiceLink

pytestmark = pytest.mark.ros
SIM = str(REPO / 'ros2_ws/install/trl_sim/lib/trl_sim/sim_node')
# ROS 2 Jazzy's share/tf2_msgs/msg/TFMessage.json (the wheels mode builds vendor/tf2_msgs; it must be the same type)
JAZZY_TFMESSAGE = 'RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087'


def _spin_until(executor, condition, timeout=20.0):
    import time
    deadline = time.monotonic() + timeout
    while not condition() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    return condition()


def _link(name):
    """The calls go through a ServiceLink: a first reply after discovery can be lost (ros2/rmw#372); its retries
    keep the request_id, so a step is never taken twice (the clock test counts them)."""
    return ServiceLink(name, timeout_s=30.0, retry_after_s=1.0)


def _node(tmp_path, ns, *params):
    return start_process([SIM, '--ros-args', *params, '-r', f'__ns:={ns}'], tmp_path / f'{ns.strip("/")}.log')


def test_the_tf2_msgs_type_is_jazzys():
    from ament_index_python.packages import get_package_share_directory
    share = pathlib.Path(get_package_share_directory('tf2_msgs'))
    hashes = json.loads((share / 'msg' / 'TFMessage.json').read_text())['type_hashes']
    assert {h['type_name']: h['hash_string'] for h in hashes}['tf2_msgs/msg/TFMessage'] == JAZZY_TFMESSAGE


@pytest.mark.parametrize('task,period_ns', [('maze7', 100_000_000), ('grasp', 40_000_000)])
def test_clock_advances_by_the_control_period_per_step_and_stamps_follow_it(tmp_path, task, period_ns):
    ns = f'/clk_{task}'  # a namespace of its own: the previous case's node may linger in the graph a while
    proc = _node(tmp_path, ns, '-p', f'task:={task}', '-p', 'use_sim_time:=true')
    try:
        with ros_client('clock_client') as (node, executor):
            ticks = []
            node.create_subscription(Clock, '/clock', lambda m: ticks.append(m.clock.sec * 10**9 + m.clock.nanosec),
                                     QoSProfile(depth=100))
            link = _link('clock_steps')
            try:
                driver = DriverClient(link, f'{ns}/sim_node')
                driver.reset()  # up; a reset takes no time

                def publishing():
                    return any(i.node_namespace == ns for i in node.get_publishers_info_by_topic('/clock'))
                assert _spin_until(executor, publishing), 'no /clock publisher'
                _spin_until(executor, lambda: False, timeout=0.5)  # our subscription matched it too
                stamps = []
                for i in range(5):
                    stamp = driver.step(i % 2).observation.image.header.stamp
                    stamps.append(stamp.sec * 10**9 + stamp.nanosec)
                driver.reset()
                driver.step(0)
            finally:
                link.close()
            assert _spin_until(executor, lambda: ticks and ticks[-1] == 6 * period_ns), ticks
    finally:
        assert stop_process(proc) == 0, (tmp_path / f'{ns.strip("/")}.log').read_text()
    assert stamps == [k * period_ns for k in range(1, 6)]  # use_sim_time: each step's stamp is the new sim time
    steps = [t for t in ticks if t > 0]
    assert steps == [k * period_ns for k in range(1, 7)], ticks  # exactly one period per lock-step, none for reset


def test_camera_info_and_tf_give_the_cameras_model_and_pose(tmp_path):
    """grasp: camera_info's K is the depth camera's (fovy 70, 64 x 64) in camera_optical_frame; composing /tf
    (world -> base_link -> camera_link) and /tf_static (-> camera_optical_frame) gives the pose MuJoCo has for
    the camera in the same state, the optical axes turned as REP 103 says."""
    from trl_common.ros.convert import state_from_msg
    from trl_sim import camera_model
    from trl_sim.tasks import make_task
    from tf2_msgs.msg import TFMessage
    proc = _node(tmp_path, '/cam', '-p', 'task:=grasp', '-p', 'seed:=2')
    try:
        with ros_client('camera_client') as (node, executor):
            infos, tf, static = [], [], []
            node.create_subscription(CameraInfo, '/cam/sim_node/camera_info', infos.append, qos_profile_sensor_data)
            node.create_subscription(TFMessage, '/tf', tf.append, QoSProfile(depth=100))
            node.create_subscription(TFMessage, '/tf_static', static.append,
                                     QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
            link = _link('camera_steps')
            try:
                driver = DriverClient(link, '/cam/sim_node')
                driver.reset()
                assert _spin_until(executor, lambda: node.count_publishers('/tf') >= 1 and static)
                result = None
                for _ in range(40):
                    result = driver.step(1)
                    if _spin_until(executor, lambda: infos and tf, timeout=0.2):
                        break
                tf.clear()
                driver.step(6)
                state = state_from_msg(driver.get_state().state)  # the state that step's /tf is of
            finally:
                link.close()
            _spin_until(executor, lambda: False, timeout=1.0)  # every queued /tf taken in: the last is that step's
            assert tf
    finally:
        assert stop_process(proc) == 0, (tmp_path / 'cam.log').read_text()
    assert result is not None and infos, 'no camera_info heard'
    info = infos[-1]
    assert info.header.frame_id == 'camera_optical_frame' and info.distortion_model == 'plumb_bob'
    assert list(info.k) == pytest.approx(camera_model.intrinsics(70.0, 64, 64).ravel())
    assert list(info.d) == [0.0] * 5 and list(info.p)[3] == 0.0

    edges = {t.child_frame_id: t for msg in tf[-1:] + static for t in msg.transforms}
    assert {t.child_frame_id: t.header.frame_id for t in edges.values()} == {
        'base_link': 'world', 'end_effector': 'base_link', 'camera_link': 'base_link',
        'camera_optical_frame': 'camera_link'}

    def matrix(t):
        q = t.transform.rotation
        import mujoco
        r = np.zeros(9)
        mujoco.mju_quat2Mat(r, np.array([q.w, q.x, q.y, q.z]))
        m = np.eye(4)
        m[:3, :3], m[:3, 3] = r.reshape(3, 3), [t.transform.translation.x, t.transform.translation.y,
                                                t.transform.translation.z]
        return m
    optical = matrix(edges['base_link']) @ matrix(edges['camera_link']) @ matrix(edges['camera_optical_frame'])
    # the same state in this process: MuJoCo's own camera pose (kinematics of the joint positions only)
    task = make_task('grasp')
    task.set_state(state)
    pos, rot = camera_model.camera_pose(task.model, task.data, task.camera)
    assert np.allclose(optical[:3, 3], pos, atol=1e-3)
    assert np.allclose(optical[:3, :3], rot @ camera_model.OPTICAL_IN_CAMERA, atol=1e-3)


def test_images_offer_sensor_data_qos_and_reliable_on_request(tmp_path):
    procs = [_node(tmp_path, '/qbe', '-p', 'task:=maze7'),
             _node(tmp_path, '/qrel', '-p', 'task:=maze7', '-p', 'image_qos:=reliable')]
    try:
        with ros_client('qos_client') as (node, executor):
            got = {name: [] for name in ('be_reliable', 'be_sensor', 'rel_reliable')}
            reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
            node.create_subscription(Image, '/qbe/sim_node/image_raw', got['be_reliable'].append, reliable)
            node.create_subscription(Image, '/qbe/sim_node/image_raw', got['be_sensor'].append,
                                     qos_profile_sensor_data)
            node.create_subscription(Image, '/qrel/sim_node/image_raw', got['rel_reliable'].append, reliable)
            link = _link('qos_steps')
            try:
                drivers = [DriverClient(link, f'/{ns}/sim_node') for ns in ('qbe', 'qrel')]
                for d in drivers:
                    d.reset()
                # the drivers answer before this node's graph has discovered their publishers (seen under load)
                assert _spin_until(executor, lambda: node.get_publishers_info_by_topic('/qbe/sim_node/image_raw'))
                infos = {i.qos_profile.reliability
                         for i in node.get_publishers_info_by_topic('/qbe/sim_node/image_raw')}
                assert infos == {ReliabilityPolicy.BEST_EFFORT}
                for _ in range(40):
                    for d in drivers:
                        d.step(2)
                    if _spin_until(executor, lambda: got['be_sensor'] and got['rel_reliable'], timeout=0.2):
                        break
                _spin_until(executor, lambda: False, timeout=0.5)
            finally:
                link.close()
    finally:
        for p in procs:
            stop_process(p)
    assert got['be_sensor'] and got['rel_reliable']
    assert not got['be_reliable']  # a reliable subscriber does not match a best-effort publisher


def test_use_sim_time_in_free_run_mode_is_refused():
    out = subprocess.run([SIM, '--ros-args', '-p', 'task:=maze7', '-p', 'mode:=free_run', '-p', 'use_sim_time:=true'],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and 'use_sim_time = true with mode free_run' in out.stderr and 'no /clock' in out.stderr
