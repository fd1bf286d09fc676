"""Bags written with raw CDR read back with rosbags and decode, trl_msgs types included; info like ros2 bag."""
import pytest
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Image
from trl_msgs.msg import PhaseStatus

from trl_tools.bags import BagWriter, bag_info, trl_typestore


@pytest.mark.parametrize('storage', ['sqlite3', 'mcap'])
def test_raw_cdr_round_trips_with_trl_types(tmp_path, storage):
    path = tmp_path / 'bag'
    status = PhaseStatus(phase_index=3, k=20, step_size=7, iterations=123, success_rate=0.85, state='training')
    image = Image(height=2, width=2, encoding='mono8', step=2, data=[1, 2, 3, 4])
    with BagWriter(path, storage) as bag:
        bag.add_topic('/curriculum/phase_status', 'trl_msgs/msg/PhaseStatus')
        bag.add_topic('/sim/image_raw', 'sensor_msgs/msg/Image')
        for i in range(5):
            bag.write('/curriculum/phase_status', 1_000 + i, serialize_message(status))
        bag.write('/sim/image_raw', 2_000, serialize_message(image))
    info = bag_info(path)
    assert info.messages == 6 and info.storage == storage
    assert [(t.name, t.msgtype, t.count) for t in info.topics] == [
        ('/curriculum/phase_status', 'trl_msgs/msg/PhaseStatus', 5), ('/sim/image_raw', 'sensor_msgs/msg/Image', 1)]
    assert 'Topic: /sim/image_raw | Type: sensor_msgs/msg/Image | Count: 1' in info.format()

    from rosbags.rosbag2 import Reader
    store = trl_typestore()
    with Reader(path) as reader:
        decoded = [store.deserialize_cdr(raw, c.msgtype) for c, _, raw in reader.messages()]
    phases = [m for m in decoded if hasattr(m, 'phase_index')]
    assert phases[0].phase_index == 3 and phases[0].success_rate == 0.85 and phases[0].state == 'training'


def test_bad_input(tmp_path):
    with pytest.raises(ValueError, match="storage 'zip'"):
        BagWriter(tmp_path / 'a', 'zip')
    (tmp_path / 'taken').mkdir()
    with pytest.raises(FileExistsError, match='never overwritten'):
        BagWriter(tmp_path / 'taken')
    with BagWriter(tmp_path / 'b') as bag:
        with pytest.raises(ValueError, match='unknown to the bag typestore'):
            bag.add_topic('/x', 'no_pkg/msg/Nothing')
    with pytest.raises(ValueError, match='not a rosbag2 folder'):
        bag_info(tmp_path / 'taken')
