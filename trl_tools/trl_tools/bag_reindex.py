"""`trl bag reindex BAG` (as `ros2 bag reindex`): rebuild metadata.yaml from the storage file, after a recorder
was killed; and the check `trl bag info` makes first, whether metadata.yaml still matches the storage.

A sqlite3 file whose commit a kill cut short is rolled back first (by opening it with sqlite, which does that
for a hot journal); rosbags reads bags with `immutable=1`, which ignores journals, so it must not see one. An
mcap file without its footer is repaired (bag_mcap_repair).
"""
import pathlib
import sqlite3
from typing import Dict, Optional, Tuple

from rosbags.rosbag2 import Reader
from rosbags.rosbag2.errors import ReaderError

from trl_tools import bag_mcap_repair
from trl_tools.bag_metadata import NO_MESSAGES, storage_files, write_metadata

JOURNAL_MAGIC = bytes.fromhex('d9d505f920a163d7')


def _commit_cut_short(db: pathlib.Path) -> bool:
    """SQLite file format, rollback journal header: magic and page count stay 0 until the journal is synced,
    just before the database file is written. Both set: a kill may have left the file half written."""
    try:
        with db.with_name(db.name + '-journal').open('rb') as f:
            head = f.read(12)
    except FileNotFoundError:
        return False
    return head[:8] == JOURNAL_MAGIC and head[8:12] != bytes(4)


def _wal_pending(db: pathlib.Path) -> bool:
    """A WAL (other writers' bags) holds commits that readers with immutable=1 do not see."""
    wal = db.with_name(db.name + '-wal')
    return wal.exists() and wal.stat().st_size > 0


def _recover_sqlite(db: pathlib.Path) -> Optional[str]:
    journal, wal = db.with_name(db.name + '-journal'), db.with_name(db.name + '-wal')
    if not (journal.exists() or wal.exists()):
        return None
    cut, had_wal = _commit_cut_short(db), _wal_pending(db)
    con = sqlite3.connect(db, timeout=1.0, isolation_level=None)
    try:
        # Taking the write lock replays a hot journal first; a live writer holds the lock and makes this fail.
        con.execute('BEGIN IMMEDIATE')
        if journal.exists():
            journal.unlink()  # never synced, so it undoes nothing, and with the lock held it is nobody's
        con.execute('ROLLBACK')
    except sqlite3.Error as exc:
        raise ValueError(f'{db}: {exc} (is the recorder still running?)') from None
    finally:
        con.close()  # the last connection checkpoints a WAL into the file
    if had_wal:
        return f'checkpointed {wal.name} into {db.name}'
    return f'rolled back a commit cut short in {db.name}' if cut else f'removed the unused {journal.name}'


def _storage_summary(storage: pathlib.Path):
    """(connections with their stored counts, start_ns, duration_ns), read from the storage file alone."""
    try:
        with Reader(storage) as reader:
            count = reader.message_count
            start = reader.start_time if count else NO_MESSAGES
            duration = reader.duration - 1 if count else 0  # rosbags' readers add 1 ns; metadata.yaml does not
            return list(reader.connections), start, duration
    except ReaderError as exc:
        raise ValueError(f'{storage}: unreadable: {exc}') from None


def _counts(connections) -> Dict[Tuple[str, str], int]:
    return {(c.topic, c.msgtype): c.msgcount for c in connections}


def stale_reason(bag: pathlib.Path, storage: pathlib.Path) -> Optional[str]:
    """Why metadata.yaml cannot be trusted for this storage file, or None."""
    if storage.suffix == '.db3' and _commit_cut_short(storage):
        return f'{storage.name} holds a commit that a kill cut short'
    if storage.suffix == '.db3' and _wal_pending(storage):
        return f'{storage.name}-wal holds commits not yet in {storage.name}'
    if storage.suffix == '.mcap' and not bag_mcap_repair.has_footer(storage):
        return f'{storage.name} has no footer (the recorder was killed before closing it)'
    try:
        stored = _counts(_storage_summary(storage)[0])
    except ValueError as exc:
        return str(exc)
    try:
        with Reader(bag) as reader:
            listed = _counts(reader.connections)
    except ReaderError as exc:
        return f'metadata.yaml is unreadable ({exc})'
    if listed != stored:
        return (f'metadata.yaml is stale: it lists {sum(listed.values())} messages on {len(listed)} topics, '
                f'{storage.name} holds {sum(stored.values())} on {len(stored)}')
    return None


def reindex(bag) -> str:
    """Rebuild BAG/metadata.yaml from its storage file; returns one line saying what was done."""
    bag = pathlib.Path(bag)
    if not bag.is_dir():
        raise ValueError(f'{bag}: no such folder')
    files = storage_files(bag)
    if not files:
        raise ValueError(f'{bag}: no storage file (*.db3 or *.mcap) to reindex')
    if len(files) > 1:
        raise ValueError(f'{bag}: {len(files)} storage files ({", ".join(p.name for p in files)}); '
                         'split bags are not supported')
    storage = files[0]
    note = _recover_sqlite(storage) if storage.suffix == '.db3' else bag_mcap_repair.repair(storage)
    connections, start, duration = _storage_summary(storage)
    write_metadata(bag, storage.name, [(c, c.msgcount) for c in connections], start, duration)
    total = sum(c.msgcount for c in connections)
    return f'{bag}: metadata.yaml rebuilt from {storage.name} (messages: {total}, topics: {len(connections)})' \
        + (f'; {note}' if note else '')
