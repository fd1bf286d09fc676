"""Bags written with raw CDR read back with rosbags and decode, trl_msgs types included; info like ros2 bag.
A writer killed with SIGKILL leaves what it flushed; `trl bag reindex` rebuilds metadata.yaml from the storage."""
import signal
import struct
import subprocess
import sys

import pytest
from rclpy.serialization import serialize_message
from rosbags.rosbag2 import Reader
from sensor_msgs.msg import Image
from std_msgs.msg import String
from trl_msgs.msg import PhaseStatus

from trl_tools import cli
from trl_tools.bag_reindex import reindex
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

    store = trl_typestore()
    with Reader(path) as reader:
        decoded = [store.deserialize_cdr(raw, c.msgtype) for c, _, raw in reader.messages()]
    phases = [m for m in decoded if hasattr(m, 'phase_index')]
    assert phases[0].phase_index == 3 and phases[0].success_rate == 0.85 and phases[0].state == 'training'


@pytest.mark.parametrize('storage', ['sqlite3', 'mcap'])
def test_every_metadata_record_of_a_bag_names_the_ros_distro(tmp_path, storage, monkeypatch):
    """metadata.yaml, the db3's schema and metadata tables, the mcap's rosbag2 metadata record: each says the
    distro (rosbags alone writes 'rosbags' into the storage's)."""
    import sqlite3
    import yaml
    monkeypatch.setenv('ROS_DISTRO', 'jazzy')
    path = tmp_path / 'bag'
    with BagWriter(path, storage) as bag:
        bag.add_topic('/chatter', 'std_msgs/msg/String')
        bag.write('/chatter', 1_000, serialize_message(String(data='hi')))
    assert yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']['ros_distro'] == 'jazzy'
    if storage == 'sqlite3':
        with sqlite3.connect(path / 'bag.db3') as db:
            assert db.execute('SELECT ros_distro FROM schema').fetchall() == [('jazzy',)]
            [(text,)] = db.execute('SELECT metadata FROM metadata').fetchall()
    else:
        raw = (path / 'bag.mcap').read_bytes()
        start = raw.index(b'serialized_metadata') + len(b'serialized_metadata')
        size = struct.unpack('<I', raw[start:start + 4])[0]
        text = raw[start + 4:start + 4 + size].decode()
    stored = yaml.safe_load(text)
    assert stored['ros_distro'] == 'jazzy' and stored['message_count'] == 1
    with Reader(path) as reader:  # and the bag still reads
        assert [c.topic for c, _, _ in reader.messages()] == ['/chatter']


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


# A writer process that flushes 5 messages, writes more, and SIGKILLs itself: what a killed recorder leaves.
# Mode spill lets sqlite write uncommitted pages to the file, the state a kill in the middle of a commit leaves;
# mode wal keeps commits in a write-ahead log, as other writers' sqlite3 bags may.
KILLED_WRITER = '''
import os, signal, sys
from rclpy.serialization import serialize_message
from std_msgs.msg import String
from trl_tools.bags import BagWriter
path, storage, size, mode = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
bag = BagWriter(path, storage)
if mode == 'spill':
    bag._writer.storage.conn.execute('PRAGMA cache_spill = ON')
if mode == 'wal':
    bag._writer.storage.conn.execute('PRAGMA journal_mode = WAL')
bag.add_topic('/a', 'std_msgs/msg/String')
for i in range(5):
    bag.write('/a', 1_000 + i, serialize_message(String(data=f'm{i}')))
bag.flush()
for i in range(3):
    bag.write('/a', 2_000 + i, serialize_message(String(data='x' * size)))
os.kill(os.getpid(), signal.SIGKILL)
'''


def killed_bag(path, storage, unflushed_bytes, mode='plain'):
    out = subprocess.run([sys.executable, '-c', KILLED_WRITER, str(path), storage, str(unflushed_bytes), mode],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == -signal.SIGKILL, out.stderr
    return path


def read_strings(path):
    store = trl_typestore()
    with Reader(path) as reader:
        return [store.deserialize_cdr(raw, c.msgtype).data for c, _, raw in reader.messages()]


# unflushed: 3 MB for sqlite3 (more than its 2 MB page cache, so pages would spill without cache_spill = OFF),
# 300 kB for mcap (under rosbags' 1 MiB chunk, so nothing past the flush reaches the file)
@pytest.mark.parametrize('storage,unflushed', [('sqlite3', 1_000_000), ('mcap', 100_000)])
def test_a_killed_writer_leaves_what_it_flushed(tmp_path, storage, unflushed):
    bag = killed_bag(tmp_path / 'bag', storage, unflushed)
    if storage == 'sqlite3':  # readable as it is, with rosbags' own Reader too
        assert bag_info(bag).messages == 5
        assert read_strings(bag) == [f'm{i}' for i in range(5)]
    else:  # no footer until close: reindex repairs it, here with part of a record after the last whole one
        with pytest.raises(ValueError, match='no footer.*run `trl bag reindex'):
            bag_info(bag)
        with (bag / 'bag.mcap').open('ab') as f:
            f.write(struct.pack('<BQ', 0x06, 1000) + b'partial')
    note = reindex(bag)
    assert '(messages: 5, topics: 1)' in note and (storage == 'sqlite3' or 'cut 16' in note)
    info = bag_info(bag)
    assert info.storage == storage and [(t.name, t.count) for t in info.topics] == [('/a', 5)]
    assert info.start_ns == 1_000 and info.end_ns == 1_005
    assert read_strings(bag) == [f'm{i}' for i in range(5)]


@pytest.mark.parametrize('mode,problem,done', [
    ('spill', 'bag.db3 holds a commit that a kill cut short', 'rolled back a commit cut short in bag.db3'),
    ('wal', 'bag.db3-wal holds commits not yet in bag.db3', 'checkpointed bag.db3-wal into bag.db3')],
    ids=['spill', 'wal'])
def test_sqlite_journals_are_replayed_before_reading(tmp_path, mode, problem, done):
    bag = killed_bag(tmp_path / 'bag', 'sqlite3', 1_000_000, mode)
    if mode == 'spill':
        assert (bag / 'bag.db3').stat().st_size > 1_000_000  # uncommitted pages reached the file (flushed: 28 kB)
    with pytest.raises(ValueError, match=f'{problem}: run `trl bag reindex'):
        bag_info(bag)
    assert done in reindex(bag)
    assert sorted(p.name for p in bag.iterdir()) == ['bag.db3', 'metadata.yaml']
    assert bag_info(bag).messages == 5 and read_strings(bag) == [f'm{i}' for i in range(5)]


def test_stale_or_missing_metadata_says_to_reindex(tmp_path, capsys):
    path = tmp_path / 'bag'
    with BagWriter(path) as bag:
        assert bag_info(path).messages == 0  # metadata.yaml from the start
        bag.add_topic('/a', 'std_msgs/msg/String')
        bag.write('/a', 1, serialize_message(String(data='one')))
        bag.flush()
        early = (path / 'metadata.yaml').read_text()
        bag.write('/a', 2, serialize_message(String(data='two')))
    (path / 'metadata.yaml').write_text(early)
    with pytest.raises(ValueError, match='stale: it lists 1 messages on 1 topics, bag.db3 holds 2.*trl bag reindex'):
        bag_info(path)
    (path / 'metadata.yaml').unlink()
    assert cli.main(['bag', 'info', str(path)]) == 1
    assert f'no metadata.yaml (was the recorder killed?): run `trl bag reindex {path}`' in capsys.readouterr().err
    assert cli.main(['bag', 'reindex', str(path)]) == 0
    assert bag_info(path).messages == 2 and read_strings(path) == ['one', 'two']


def test_reindex_bad_input(tmp_path, capsys):
    assert cli.main(['bag', 'reindex', str(tmp_path / 'none')]) == 1
    assert capsys.readouterr().err == f'trl bag reindex: {tmp_path / "none"}: no such folder\n'
    assert cli.main(['bag', 'reindex', str(tmp_path)]) == 1
    assert capsys.readouterr().err == f'trl bag reindex: {tmp_path}: no storage file (*.db3 or *.mcap) to reindex\n'
    (tmp_path / 'x.mcap').write_bytes(b'\x89MCAP0\r\n\x01\x40')
    assert cli.main(['bag', 'reindex', str(tmp_path)]) == 1
    assert 'cut off inside its header record' in capsys.readouterr().err
