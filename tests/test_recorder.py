"""The recorder, as a real process next to a real sim_node: topics recorded, trl_msgs types included, the bag
finalised after SIGTERM and readable with rosbags; `trl bag info` reads it; bad parameters exit at once. Killed
with SIGKILL, it leaves what it flushed, and `trl bag reindex` rebuilds metadata.yaml."""
import os
import signal
import subprocess
import time

import pytest
from ruamel.yaml import YAML
from std_msgs.msg import String
from trl_msgs.msg import Action, PhaseStatus
from trl_msgs.srv import Step

from helpers.ros_proc import REPO, call_service, ros_client, start_process, stop_process
from trl_tools.bags import bag_info, trl_typestore

pytestmark = pytest.mark.ros
INSTALL = REPO / 'ros2_ws/install'
SIM = str(INSTALL / 'trl_sim/lib/trl_sim/sim_node')
RECORDER = str(INSTALL / 'trl_tools/lib/trl_tools/recorder')
TRL = str(INSTALL / 'trl_tools/lib/trl_tools/trl')


def _spin_while(executor, deadline, busy):
    """Spin until `busy()` is false or the monotonic `deadline` passes."""
    while time.monotonic() < deadline and busy():
        executor.spin_once(timeout_sec=0.1)


def _flushed(bag, least):
    """metadata.yaml (rewritten by the recorder after every flush) counts at least `least[topic]` per topic."""
    import yaml
    try:
        info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    except (OSError, KeyError, TypeError, yaml.YAMLError):
        return False
    counts = {t['topic_metadata']['name']: t['message_count'] for t in info.get('topics_with_message_count') or []}
    return all(counts.get(topic, 0) >= n for topic, n in least.items())


def _step_until_recorded(node, executor, step, bag, topic, least, deadline, publish_status=None):
    """Step the sim until the recorder's metadata counts at least `least` messages on `topic` (its best-effort image
    topic): the test node seeing the recorder's subscription in the graph does not mean the sim's writer has matched
    it yet, so an image published right then may never reach the recorder (CI: 7 of 8 recorded). Returns the steps
    taken; each one is followed by `publish_status(i)` when given."""
    steps, next_extra = 0, 0.0
    while time.monotonic() < deadline and not _flushed(bag, {topic: least}):
        # a step per image wanted, then one more every 1.5 s (the recorder flushes every second) until enough
        # are recorded
        if steps < least or time.monotonic() >= next_extra:
            call_service(node, executor, step, Step.Request(action=Action(discrete=steps % 4)))
            if publish_status:
                publish_status(steps)
            steps += 1
            if steps >= least:
                next_extra = time.monotonic() + 1.5
        executor.spin_once(timeout_sec=0.1 if steps >= least else 0.0)
    assert _flushed(bag, {topic: least}), f'{topic}: fewer than {least} messages recorded after {steps} steps'
    return steps


def test_records_topics_and_finalises_on_sigterm(tmp_path):
    bag = tmp_path / 'bag'
    sim = start_process([SIM, '--ros-args', '-p', 'task:=maze7', '-r', '__ns:=/rec'], tmp_path / 'sim.log')
    rec = start_process([RECORDER, '--ros-args', '-p', 'topics:=["/rec/sim_node/image_raw", "/rec/status"]',
                         '-p', f'output:={bag}'], tmp_path / 'rec.log')
    try:
        with ros_client('rec_test') as (node, executor):
            step = node.create_client(Step, '/rec/sim_node/step')
            from trl_common.ros.node_runtime import latched_qos
            pub = node.create_publisher(PhaseStatus, '/rec/status', latched_qos())  # as phase_status is
            assert step.wait_for_service(timeout_sec=30)
            deadline = time.monotonic() + 30
            while time.monotonic() < deadline and node.count_subscribers('/rec/status') == 0:
                pub.publish(PhaseStatus(phase_index=1))
                executor.spin_once(timeout_sec=0.1)
            assert node.count_subscribers('/rec/status') == 1, (tmp_path / 'rec.log').read_text()
            _spin_while(executor, deadline, lambda: node.count_subscribers('/rec/sim_node/image_raw') < 1)
            _step_until_recorded(
                node, executor, step, bag, '/rec/sim_node/image_raw', 10, deadline,
                lambda i: pub.publish(PhaseStatus(phase_index=2, k=20, success_rate=0.5, state='training')))
            # the status topic is reliable (the recorder flushes every second)
            _spin_while(executor, deadline, lambda: not _flushed(bag, {'/rec/status': 10}))
        rec.send_signal(signal.SIGTERM)
        assert rec.wait(timeout=15) == 0, (tmp_path / 'rec.log').read_text()
    finally:
        stop_process(rec)
        stop_process(sim)
    info = bag_info(bag)
    counts = {t.name: (t.msgtype, t.count) for t in info.topics}
    assert (counts['/rec/sim_node/image_raw'][0] == 'sensor_msgs/msg/Image'
            and counts['/rec/sim_node/image_raw'][1] >= 10)
    assert counts['/rec/status'][0] == 'trl_msgs/msg/PhaseStatus' and counts['/rec/status'][1] >= 10

    from rosbags.rosbag2 import Reader
    store = trl_typestore()
    with Reader(bag) as reader:
        statuses = [store.deserialize_cdr(raw, c.msgtype) for c, _, raw in reader.messages()
                    if c.topic == '/rec/status']
    assert statuses[-1].phase_index == 2 and statuses[-1].state == 'training'

    out = subprocess.run([TRL, 'bag', 'info', str(bag)], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and 'Type: trl_msgs/msg/PhaseStatus' in out.stdout

    # metadata.yaml: the publishers' real QoS (playback keeps the status latched, the images best effort) and
    # the distro
    import yaml
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['ros_distro'] == 'jazzy'
    qos = {t['topic_metadata']['name']: t['topic_metadata']['offered_qos_profiles']
           for t in meta['topics_with_message_count']}
    [status], [image] = qos['/rec/status'], qos['/rec/sim_node/image_raw']
    # (DDS discovery carries no history depth: the graph says 0, as `ros2 bag record` writes it too)
    assert (status['durability'], status['reliability']) == ('transient_local', 'reliable')
    assert (image['durability'], image['reliability']) == ('volatile', 'best_effort')  # history: unknown (graph)


@pytest.mark.parametrize('params,needle', [([], 'parameter topics: give at least one topic'),
                                           (['-p', 'topics:=["relative"]', '-p', 'output:=/tmp/x'], 'absolute'),
                                           (['-p', 'topics:=["/a"]'], 'parameter output'),
                                           (['-p', 'topics:=["/a"]', '-p', 'output:=/tmp/y', '-p', 'storage:=zip'],
                                            "storage = 'zip'")])
def test_bad_parameters_exit_at_once(params, needle):
    out = subprocess.run([RECORDER, '--ros-args', *params], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and needle in out.stderr


def test_bag_info_on_a_missing_bag_says_so(tmp_path):
    out = subprocess.run([TRL, 'bag', 'info', str(tmp_path)], capture_output=True, text=True, timeout=60)
    assert out.returncode == 1 and 'not a rosbag2 folder' in out.stderr


def wait_for(condition, what, timeout=30.0):
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, f'timed out waiting for {what}'
        time.sleep(0.05)


def listed_count(bag):
    """message_count of metadata.yaml, or None before it is there."""
    try:
        return YAML(typ='safe').load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information'][
            'message_count']
    except FileNotFoundError:
        return None


@pytest.mark.parametrize('storage', ['sqlite3', 'mcap'])
def test_sigkill_leaves_the_flushed_messages_and_reindex_rebuilds_metadata(tmp_path, storage):
    bag = tmp_path / 'bag'
    rec = start_process([RECORDER, '--ros-args', '-p', 'topics:=["/kill/chatter"]', '-p', f'output:={bag}',
                         '-p', f'storage:={storage}'], tmp_path / 'rec.log')
    try:
        wait_for(lambda: listed_count(bag) == 0, 'metadata.yaml written at the start')
        with ros_client('kill_test') as (node, executor):
            pub = node.create_publisher(String, '/kill/chatter', 10)
            deadline = time.monotonic() + 30
            while time.monotonic() < deadline and node.count_subscribers('/kill/chatter') == 0:
                executor.spin_once(timeout_sec=0.1)
            assert node.count_subscribers('/kill/chatter') == 1, (tmp_path / 'rec.log').read_text()
            for i in range(20):
                pub.publish(String(data=f'hello {i}'))
                executor.spin_once(timeout_sec=0.01)
            wait_for(lambda: listed_count(bag) == 20, 'a flush of all 20 messages')
        os.killpg(rec.pid, signal.SIGKILL)
        assert rec.wait(timeout=15) == -signal.SIGKILL
    finally:
        stop_process(rec)

    out = subprocess.run([TRL, 'bag', 'info', str(bag)], capture_output=True, text=True, timeout=60)
    if storage == 'sqlite3':  # reads as the kill left it
        assert out.returncode == 0 and 'Topic: /kill/chatter | Type: std_msgs/msg/String | Count: 20' in out.stdout
    else:  # the footer is written on close only
        assert out.returncode == 1 and f'run `trl bag reindex {bag}`' in out.stderr
    out = subprocess.run([TRL, 'bag', 'reindex', str(bag)], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and '(messages: 20, topics: 1)' in out.stdout, out.stderr

    from rosbags.rosbag2 import Reader
    store = trl_typestore()
    with Reader(bag) as reader:
        assert reader.message_count == 20 and [c.msgcount for c in reader.connections] == [20]
        texts = [store.deserialize_cdr(raw, c.msgtype).data for c, _, raw in reader.messages()]
    assert texts == [f'hello {i}' for i in range(20)]


def test_trl_bag_record_records_mcap_until_ctrl_c_and_refuses_bad_input(tmp_path):
    bag = tmp_path / 'bag'
    sim = start_process([SIM, '--ros-args', '-p', 'task:=maze7', '-r', '__ns:=/brec'], tmp_path / 'sim.log')
    rec = start_process([TRL, 'bag', 'record', '/brec/sim_node/image_raw', '-o', str(bag), '--storage', 'mcap'],
                        tmp_path / 'rec.log')
    try:
        with ros_client('bag_record_test') as (node, executor):
            step = node.create_client(Step, '/brec/sim_node/step')
            assert step.wait_for_service(timeout_sec=30)
            deadline = time.monotonic() + 30
            _spin_while(executor, deadline, lambda: node.count_subscribers('/brec/sim_node/image_raw') < 1)
            _step_until_recorded(node, executor, step, bag, '/brec/sim_node/image_raw', 8, deadline)
        rec.send_signal(signal.SIGINT)
        assert rec.wait(timeout=15) == 0, (tmp_path / 'rec.log').read_text()
    finally:
        stop_process(rec)
        stop_process(sim)
    info = bag_info(bag)
    assert info.storage == 'mcap' and {t.name: t.count for t in info.topics}['/brec/sim_node/image_raw'] >= 8
    # an independent reader (the mcap libraries, not rosbags) decodes every message from the file's own schemas
    from mcap_ros2.reader import read_ros2_messages
    [storage] = list(bag.glob('*.mcap'))
    images = [m.ros_msg for m in read_ros2_messages(str(storage)) if m.channel.topic == '/brec/sim_node/image_raw']
    assert len(images) >= 8 and all(i.encoding == 'mono8' and (i.width, i.height) == (9, 9) for i in images)
    import yaml
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    [qos] = meta['topics_with_message_count'][0]['topic_metadata']['offered_qos_profiles']
    assert meta['ros_distro'] == 'jazzy' and qos['reliability'] == 'best_effort'
    relative = subprocess.run([TRL, 'bag', 'record', 'image_raw', '-o', str(tmp_path / 'x')], capture_output=True,
                              text=True, timeout=60)
    assert relative.returncode == 2 and 'topics must be absolute names' in relative.stderr
    zipped = subprocess.run([TRL, 'bag', 'record', '/a', '-o', str(tmp_path / 'y'), '--storage', 'zip'],
                            capture_output=True, text=True, timeout=60)
    assert zipped.returncode == 2 and "invalid choice: 'zip' (choose from 'sqlite3', 'mcap')" in zipped.stderr
