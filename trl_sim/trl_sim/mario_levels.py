"""Where a Super Mario Bros. level ends, read from the ROM's area data: the completion degree's denominator for
levels nobody has played through here (paper Table 2: "the mean length they move divided by all length of
current level"; 1-2 and 1-3 for a policy trained on 1-1).

Area data, as the game's area parser reads it (the SMB disassembly's DecodeAreaData): after a 2-byte header,
2 bytes per object up to 0xFD. Byte 1: column (high nybble) and row (low nybble) within a page of 16 columns of
16 px; byte 2: bit 7 moves the object to the next page. Row 13 with bit 6 of byte 2 clear skips to page
(byte 2 & 0x1F); row 13 with bit 6 set is a special object, 0x01 the flagpole. Row 15, (byte 2 >> 4) & 7 = 4, is
the sideways exit pipe (1-2 ends in one: its flagpole stands in another area). The game points RAM 0xE7/0xE8
(AreaData) at the first object once a level is loaded, so a booted level says where its own data is.

Checked against a play-through: 1-1's flagpole object stands at 3,168 px and Mario grabs the pole at 3,161
(trl_sim.mario.FLAG_X, measured by trl_sim.mario_playthrough), 7 px before it: GRAB_OFFSET.
"""
import dataclasses
from typing import List

RAM_AREA_DATA = 0x00E7        # AreaDataLow, AreaDataHigh: the current area's first object in CPU memory
PRG_START, INES_HEADER = 0x8000, 16
END_OF_AREA = 0xFD
GRAB_OFFSET = 7               # Mario's x on grabbing the pole, before the flagpole object's
PAGE_PX, COLUMN_PX = 256, 16


@dataclasses.dataclass(frozen=True)
class AreaObject:
    x: int                    # px from the area's left edge
    row: int
    kind: str                 # 'flagpole', 'exit_pipe' or '' (any other)


def area_objects(rom: bytes, address: int) -> List[AreaObject]:
    """The objects of the area whose first object is at CPU `address` (an NROM game: PRG at 0x8000)."""
    def byte(a: int) -> int:
        return rom[INES_HEADER + a - PRG_START]
    out, page, a = [], 0, address
    while byte(a) != END_OF_AREA:
        if a - address > 2 * 512:
            raise ValueError(f'mario: no end of the area data at {address:#06x} within 512 objects')
        first, second = byte(a), byte(a + 1)
        row, column = first & 0x0F, first >> 4
        if second & 0x80:
            page += 1
        if row == 0x0D and not second & 0x40:
            page = second & 0x1F  # a page skip, no object
        else:
            kind = ('flagpole' if row == 0x0D and second & 0x3F == 0x01 else
                    'exit_pipe' if row == 0x0F and (second >> 4) & 0x07 == 4 else '')
            out.append(AreaObject(page * PAGE_PX + column * COLUMN_PX, row, kind))
        a += 2
    return out


def level_end_x(objects: List[AreaObject]) -> int:
    """Where the level's main area ends for Mario, in px: at the flagpole, where he grabs it; else at its exit
    pipe (1-2). ValueError when the area has neither."""
    poles = [o.x for o in objects if o.kind == 'flagpole']
    if poles:
        return poles[0] - GRAB_OFFSET
    pipes = [o.x for o in objects if o.kind == 'exit_pipe']
    if pipes:
        return pipes[-1]
    raise ValueError('mario: the area has neither a flagpole nor an exit pipe')


def area_data_address(task) -> int:
    """Where the area data of a trl_sim.mario.Mario task as loaded (a boot or a snapshot) begins."""
    return task.nes[RAM_AREA_DATA] | task.nes[RAM_AREA_DATA + 1] << 8


def measured_end_x(task) -> int:
    """level_end_x of a trl_sim.mario.Mario task as loaded (a boot or the level's start state)."""
    from trl_sim.mario import rom_path
    return level_end_x(area_objects(rom_path().read_bytes(), area_data_address(task)))
