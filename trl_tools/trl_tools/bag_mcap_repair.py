"""Make an mcap file cut off by a kill readable again.

rosbags' mcap writer puts the summary and footer at the end only on close(); readers (rosbags included) refuse a
file without its footer. The recorder writes whole chunk records at every flush, so a killed file is a run of
whole records, maybe followed by part of one. Repair cuts that part off and ends the file with DataEnd and a
footer that names no summary: a valid unindexed mcap, which readers scan from the start.
"""
import pathlib
import struct
from typing import Optional

MAGIC = b'\x89MCAP0\r\n'
HEADER, FOOTER, DATA_END = 0x01, 0x02, 0x0F
# records that may stand in an mcap data section: header, schema, channel, message, chunk, message index,
# attachment, metadata. Anything else (summary records, garbage) ends what can be kept.
DATA_OPS = {0x01, 0x03, 0x04, 0x05, 0x06, 0x07, 0x09, 0x0C}


def has_footer(path) -> bool:
    with pathlib.Path(path).open('rb') as f:
        f.seek(0, 2)
        if f.tell() < len(MAGIC) + 37:
            return False
        f.seek(-37, 2)
        tail = f.read()  # footer record (1 + 8 + 20 bytes), then the magic
    return tail[:9] == struct.pack('<BQ', FOOTER, 20) and tail[-8:] == MAGIC


def _whole_records_end(f, size: int) -> int:
    """Offset just after the last whole data-section record."""
    pos = len(MAGIC)
    while pos + 9 <= size:
        f.seek(pos)
        op, length = struct.unpack('<BQ', f.read(9))
        end = pos + 9 + length
        if op not in DATA_OPS or end > size or (pos == len(MAGIC)) != (op == HEADER):
            break
        pos = end
    return pos


def repair(path) -> Optional[str]:
    """None if the file has its footer; else repair it in place and say what was done."""
    path = pathlib.Path(path)
    if has_footer(path):
        return None
    with path.open('r+b') as f:
        size = f.seek(0, 2)
        f.seek(0)
        if f.read(len(MAGIC)) != MAGIC:
            raise ValueError(f'{path}: not an mcap file (no magic at its start)')
        end = _whole_records_end(f, size)
        if end == len(MAGIC):
            raise ValueError(f'{path}: cut off inside its header record; nothing to recover')
        f.truncate(end)
        f.seek(end)
        f.write(struct.pack('<BQI', DATA_END, 4, 0))           # data end, no crc
        f.write(struct.pack('<BQQQI', FOOTER, 20, 0, 0, 0))    # footer: no summary, no crc
        f.write(MAGIC)
    return f'repaired {path.name}: kept {end} bytes of whole records, cut {size - end}, added a footer'
