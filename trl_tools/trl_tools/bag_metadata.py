"""metadata.yaml of a rosbag2 folder (version 9, as rosbags writes it), for the recorder's periodic updates and
for `trl bag reindex`. Written to a temp file and renamed over the old one, so a kill never leaves half a file."""
import io
import os
import pathlib
from typing import List, Sequence, Tuple

from rosbags.rosbag2.metadata import dump_qos_v9
from ruamel.yaml import YAML

STORAGE_IDS = {'.db3': 'sqlite3', '.mcap': 'mcap'}
NO_MESSAGES = 2**63 - 1  # rosbags' start time of a bag without messages


def ros_distro() -> str:
    """The distro whose types and QoS the bag holds: the sourced one, else jazzy (the ros-jazzy-* wheels)."""
    return os.environ.get('ROS_DISTRO') or 'jazzy'


def storage_files(bag) -> List[pathlib.Path]:
    """The storage files (*.db3, *.mcap) in a bag folder, by name."""
    return sorted(p for p in pathlib.Path(bag).iterdir() if p.suffix in STORAGE_IDS and p.is_file())


def write_metadata(bag, storage_file: str, topics: Sequence[Tuple[object, int]], start_ns: int,
                   duration_ns: int) -> None:
    """topics: (rosbags Connection, message count) pairs; start_ns is NO_MESSAGES for an empty bag."""
    count = sum(n for _, n in topics)

    def span():  # fresh dicts each time: shared ones would become YAML anchors and aliases
        return {'starting_time': {'nanoseconds_since_epoch': start_ns}, 'duration': {'nanoseconds': duration_ns}}
    info = {
        'version': 9,
        'storage_identifier': STORAGE_IDS[pathlib.Path(storage_file).suffix],
        'relative_file_paths': [storage_file],
        **span(),
        'message_count': count,
        'topics_with_message_count': [
            {'topic_metadata': {'name': c.topic, 'type': c.msgtype,
                                'serialization_format': c.ext.serialization_format,
                                'offered_qos_profiles': dump_qos_v9(list(c.ext.offered_qos_profiles)),
                                'type_description_hash': c.digest},
             'message_count': n}
            for c, n in topics],
        'compression_format': '',
        'compression_mode': '',
        'files': [{'path': storage_file, **span(), 'message_count': count}],
        'custom_data': None,
        'ros_distro': ros_distro(),
    }
    yaml = YAML(typ='safe')
    yaml.default_flow_style = False
    text = io.StringIO()
    yaml.dump({'rosbag2_bagfile_information': info}, text)
    path = pathlib.Path(bag) / 'metadata.yaml'
    tmp = path.with_suffix('.yaml.tmp')
    tmp.write_text(text.getvalue(), 'utf8')
    os.replace(tmp, path)
