"""rosbag2 files with the `rosbags` library (no rosbag2 install needed): a writer that takes raw CDR bytes, as
rclpy delivers them with raw=True, so recording never re-serialises; and a reader summary like `ros2 bag info`.

rosbags writes metadata.yaml and commits its sqlite3 transaction only on close(), so a killed recorder would
leave nothing readable. `BagWriter.flush()` commits (sqlite3) or writes out the open chunk (mcap) and rewrites
metadata.yaml; what was flushed survives a kill (mcap then needs `trl bag reindex`, see bag_reindex).

trl_msgs types are registered from the .msg files of the installed trl_msgs package, so bags carry their
definitions and any rosbags or ROS 2 reader can decode them.
"""
import dataclasses
import io
import pathlib
from typing import Dict, List, Optional

from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.rosbag2.errors import ReaderError
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from ruamel.yaml import YAML

from trl_tools.bag_metadata import ros_distro, storage_files, write_metadata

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


def with_ros_distro(metadata_text: str) -> str:
    """rosbags' serialized bag metadata (YAML) with ros_distro set to bag_metadata.ros_distro()."""
    yaml = YAML(typ='safe')
    yaml.default_flow_style = False
    info = yaml.load(metadata_text)
    info['ros_distro'] = ros_distro()
    out = io.StringIO()
    yaml.dump(info, out)
    return out.getvalue().strip()


class BagWriter:
    """Write raw CDR messages to a new bag; `flush()` makes what was written survive a kill, `close()` (or leaving
    a `with` block) finalises it."""

    def __init__(self, path, storage: str = 'sqlite3', typestore=None):
        if storage not in STORAGES:
            raise ValueError(f'storage {storage!r}: one of {sorted(STORAGES)}')
        self.path = pathlib.Path(path)
        if self.path.exists():
            raise FileExistsError(f'{self.path}: exists; a bag is never overwritten')
        self.typestore = typestore or trl_typestore()
        self._writer = Writer(self.path, version=9, storage_plugin=STORAGES[storage])
        self._writer.open()
        self.storage_id = storage
        if storage == 'sqlite3':
            # Without spilling, uncommitted pages never reach the file: between commits it stays consistent,
            # so a killed recorder's bag reads without a rollback (costs memory for one flush interval).
            self._writer.storage.conn.execute('PRAGMA cache_spill = OFF')
            self._writer.storage.conn.execute('UPDATE schema SET ros_distro = ?', (ros_distro(),))
        # rosbags' close() hands its storage the metadata with ros_distro 'rosbags' (the db3's metadata table, the
        # mcap's rosbag2 record): the storage gets it with the distro the bag's types are (as metadata.yaml has)
        close_storage = self._writer.storage.close
        self._writer.storage.close = lambda version, text: close_storage(version, with_ros_distro(text))
        self._connections: Dict[str, object] = {}
        self.counts: Dict[str, int] = {}
        self._dirty = True
        self.flush()  # metadata.yaml from the start: the folder is a bag even if the recorder dies at once

    def add_topic(self, topic: str, msgtype: str, offered_qos=()) -> None:
        """msgtype as ROS names it, 'sensor_msgs/msg/Image'; offered_qos: the publishers' profiles (rosbags Qos,
        trl_tools.bag_qos), which playback offers again."""
        if topic in self._connections:
            return
        if msgtype not in self.typestore.fielddefs:
            raise ValueError(f'{topic}: type {msgtype} is unknown to the bag typestore')
        self._connections[topic] = self._writer.add_connection(topic, msgtype, typestore=self.typestore,
                                                               offered_qos_profiles=list(offered_qos))
        self.counts[topic] = 0
        self._dirty = True

    def write(self, topic: str, timestamp_ns: int, cdr: bytes) -> None:
        self._writer.write(self._connections[topic], timestamp_ns, cdr)
        self.counts[topic] += 1
        self._dirty = True

    def flush(self) -> None:
        """Storage first, then metadata.yaml: the metadata never counts a message the storage may lack."""
        if self._writer is None or not self._dirty:
            return
        storage = self._writer.storage  # rosbags' storage writer: no public flush, so its own handles
        if self.storage_id == 'sqlite3':
            storage.conn.commit()
        else:
            if storage.chunk.bio.tell():
                storage.close_chunk()  # a whole chunk record, with its schemas and channels
            storage.bio.flush()
        w = self._writer
        write_metadata(self.path, storage.path.name, [(c, w.counts[c.id]) for c in w.connections],
                       w.min_timestamp, max(0, w.max_timestamp - w.min_timestamp))
        self._dirty = False

    def close(self) -> None:
        if self._writer is not None:
            w = self._writer
            name = w.storage.path.name
            self._writer.close()
            self._writer = None
            # rosbags' own metadata.yaml says ros_distro 'rosbags': written again as the flushes write it
            write_metadata(self.path, name, [(c, w.counts[c.id]) for c in w.connections], w.min_timestamp,
                           max(0, w.max_timestamp - w.min_timestamp))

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
    """What `ros2 bag info` prints; a ValueError naming `trl bag reindex` where metadata.yaml is missing or does
    not match the storage (a killed recorder)."""
    from trl_tools.bag_reindex import stale_reason
    path = pathlib.Path(path)
    files = storage_files(path) if path.is_dir() else []
    if not (path / 'metadata.yaml').is_file():
        if not files:
            raise ValueError(f'{path}: not a rosbag2 folder (no metadata.yaml, no *.db3 or *.mcap file)')
        raise ValueError(f'{path}: no metadata.yaml (was the recorder killed?): run `trl bag reindex {path}`')
    if len(files) == 1 and (reason := stale_reason(path, files[0])):
        raise ValueError(f'{path}: {reason}: run `trl bag reindex {path}`')
    try:
        with Reader(path) as reader:
            topics = [TopicInfo(c.topic, c.msgtype, c.msgcount) for c in reader.connections]
            storage = 'mcap' if any(p.suffix == '.mcap' for p in files) else 'sqlite3'
            return BagInfo(path, storage, reader.duration / 1e9, reader.start_time, reader.end_time,
                           reader.message_count, sorted(topics, key=lambda t: t.name))
    except ReaderError as exc:
        raise ValueError(f'{path}: {exc}') from None
