"""rosbag2 files with the `rosbags` library (no rosbag2 install needed): a writer that takes raw CDR bytes, as
rclpy delivers them with raw=True, so recording never re-serialises; and a reader summary like `ros2 bag info`.

trl_msgs types are registered from the .msg files of the installed trl_msgs package, so bags carry their
definitions and any rosbags or ROS 2 reader can decode them.
"""
import dataclasses
import pathlib
from typing import Dict, List, Optional

from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

STORAGES = {'sqlite3': StoragePlugin.SQLITE3, 'mcap': StoragePlugin.MCAP}


def trl_typestore(msg_dir: Optional[pathlib.Path] = None):
    """The Jazzy typestore plus every trl_msgs message type (services are not topics and are not needed)."""
    store = get_typestore(Stores.ROS2_JAZZY)
    if msg_dir is None:
        from ament_index_python.packages import get_package_share_directory
        msg_dir = pathlib.Path(get_package_share_directory('trl_msgs')) / 'msg'
    types = {}
    for path in sorted(pathlib.Path(msg_dir).glob('*.msg')):
        types.update(get_types_from_msg(path.read_text(), f'trl_msgs/msg/{path.stem}'))
    store.register(types)
    return store


class BagWriter:
    """Write raw CDR messages to a new bag; `close()` (or leaving a `with` block) finalises it."""

    def __init__(self, path, storage: str = 'sqlite3', typestore=None):
        if storage not in STORAGES:
            raise ValueError(f'storage {storage!r}: one of {sorted(STORAGES)}')
        self.path = pathlib.Path(path)
        if self.path.exists():
            raise FileExistsError(f'{self.path}: exists; a bag is never overwritten')
        self.typestore = typestore or trl_typestore()
        self._writer = Writer(self.path, version=9, storage_plugin=STORAGES[storage])
        self._writer.open()
        self._connections: Dict[str, object] = {}
        self.counts: Dict[str, int] = {}

    def add_topic(self, topic: str, msgtype: str) -> None:
        """msgtype as ROS names it, 'sensor_msgs/msg/Image'."""
        if topic in self._connections:
            return
        if msgtype not in self.typestore.fielddefs:
            raise ValueError(f'{topic}: type {msgtype} is unknown to the bag typestore')
        self._connections[topic] = self._writer.add_connection(topic, msgtype, typestore=self.typestore)
        self.counts[topic] = 0

    def write(self, topic: str, timestamp_ns: int, cdr: bytes) -> None:
        self._writer.write(self._connections[topic], timestamp_ns, cdr)
        self.counts[topic] += 1

    def close(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


@dataclasses.dataclass
class TopicInfo:
    name: str
    msgtype: str
    count: int


@dataclasses.dataclass
class BagInfo:
    path: pathlib.Path
    storage: str
    duration_s: float
    start_ns: int
    end_ns: int
    messages: int
    topics: List[TopicInfo]

    def format(self) -> str:
        lines = [f'Files:             {self.path}', f'Storage id:        {self.storage}',
                 f'Duration:          {self.duration_s:.3f}s', f'Start:             {self.start_ns} ns',
                 f'End:               {self.end_ns} ns', f'Messages:          {self.messages}',
                 'Topic information:']
        for t in self.topics:
            lines.append(f'  Topic: {t.name} | Type: {t.msgtype} | Count: {t.count} | Serialization Format: cdr')
        return '\n'.join(lines)


def bag_info(path) -> BagInfo:
    path = pathlib.Path(path)
    if not (path / 'metadata.yaml').is_file():
        raise ValueError(f'{path}: not a rosbag2 folder (no metadata.yaml; was the recording finalised?)')
    with Reader(path) as reader:
        topics = [TopicInfo(c.topic, c.msgtype, c.msgcount) for c in reader.connections]
        storage = 'mcap' if any(p.suffix == '.mcap' for p in path.iterdir()) else 'sqlite3'
        return BagInfo(path, storage, reader.duration / 1e9, reader.start_time, reader.end_time,
                       reader.message_count, sorted(topics, key=lambda t: t.name))
