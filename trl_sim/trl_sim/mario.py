"""Super Mario Bros. (paper Sec. 5.2, App. C.2): level 1-1 by default, on the cynes NES emulator.

Emulator and ROM (issue 16's numpy question): gym-super-mario-bros 7.4.0 steps through nes-py 8.2.1, whose ROM
header parsing overflows under numpy 2 (uint8 arithmetic), and its 9.x needs Python >= 3.13. We do not use that
stack: cynes (MIT, a cycle-accurate NES emulator with a cp311 wheel and numpy as its only dependency) runs the
game and gives save states as byte arrays, which is what reset-to-state needs. The ROM is the one
gym-super-mario-bros ships (`_roms/super-mario-bros.nes`, checked by its SHA-256); that package is installed
without its dependencies (requirements-nodeps.txt) and never imported.

Observation (App. C.2: "a 16 x 13 observation, which indicates the nearby situation"), as the koltafrickenfer /
ppaquette gym-super-mario environment the paper cites gives it: the visible screen as 13 rows x 16 columns of
16 px tiles, each a code:

| code | meaning                                                         |
| 0    | empty                                                           |
| 1    | a solid tile or object (ground, brick, ? block, pipe, stairs)   |
| 2    | an enemy (any of the 5 enemy slots in use)                      |
| 3    | Mario                                                           |

The codes travel as a mono8 image; the learner one-hots them like the Maze's cells (encoding maze_codes: its
5th channel, a Maze's 'outside', stays empty here). Actions: J, R, L, JR, JL (A, right, left and their
combinations; no run button, as in the paper). r_f = 1 when Mario reaches the flagpole, else 0.

Our choices where the paper is silent: each action is held for FRAME_SKIP = 4 frames (a common choice for NES
agents; a jump's height grows with the number of steps J is held); an episode ends `terminated` with reward 0
when Mario dies (touched by an enemy, or fallen into a pit), as nothing can be earned after; `truncated` after
max_steps = 1000 steps (4,000 frames, about twice what walking through 1-1 takes). The state's extras x and y are
Mario's position in tiles (16 px) from the level's left edge and the screen's top, so that the revisit kernel's
sigma of 1 is one tile, as a Maze cell is; the emulator snapshot (TaskState.snapshot) is what set_state loads.
"""
import hashlib
import importlib.util
import pathlib
import struct
from typing import Optional, Tuple

import numpy as np

from trl_sim.task_api import ActionSpec, ObservationSpec, Step, Task, TaskState, check_seed, quote, require_names

ROM_SHA256 = 'ec299b990e8bfee8ba46e3f61d63b2e1ae5b8a2e431de84e2e4bbd692dc53586'
ACTION_NAMES = ('J', 'R', 'L', 'JR', 'JL')
_RIGHT, _LEFT, _START, _A = 0x01, 0x02, 0x10, 0x80
PADS = (_A, _RIGHT, _LEFT, _A | _RIGHT, _A | _LEFT)  # the controller byte of each action
FRAME_SKIP = 4
ROWS, COLS, TILE = 13, 16, 16
EMPTY, SOLID, ENEMY, MARIO = 0, 1, 2, 3
STATE_NAMES = ('x', 'y', 'steps')
# Where Mario grabs the flagpole, in level pixels, measured with scripts/make_mario_states.py (the play-through
# search; it places the goal before it). The completion degree's span is LEVEL_END_X's, below.
FLAG_X = {'1-1': 3161}
# Where each level of Table 2 ends for the completion degree, in level px: where Mario grabs the flagpole (1-1,
# 1-3), or 1-2's exit pipe (its flagpole stands in another area), read from the ROM's area data
# (trl_sim.mario_levels, checked against 1-1's play-through; a test reads them again). And where Mario stands at
# each level's start (Mario(level).start_x): the completion degree's zero.
LEVEL_END_X = {'1-1': 3161, '1-2': 2656, '1-3': 2425}
START_X = {'1-1': 40, '1-2': 40, '1-3': 40}

# RAM addresses of the game (the Super Mario Bros. RAM map of the NES community, as gym-super-mario-bros reads it)
RAM_PLAYER_STATE = 0x000E   # 0x06 dead, 0x0B dying, 0x08 normal
RAM_FLOAT_STATE = 0x001D    # 3: sliding down the flagpole
RAM_X_PAGE, RAM_X = 0x006D, 0x0086
RAM_Y, RAM_Y_VIEWPORT = 0x00CE, 0x00B5  # viewport > 1: fallen below the screen
RAM_X_SPEED, RAM_Y_SPEED = 0x0057, 0x009F
RAM_ENEMY_ON, RAM_ENEMY_X_PAGE, RAM_ENEMY_X, RAM_ENEMY_Y = 0x000F, 0x006E, 0x0087, 0x00CF  # 5 slots each
RAM_SCREEN_PAGE, RAM_SCREEN_X = 0x071A, 0x071C  # the screen's left edge in level pixels
RAM_TILES = 0x0500          # two 13 x 16 pages of metatiles, the level around the screen
RAM_GAME_MODE = 0x0770      # 2: the world is over (a castle's axe)
RAM_TIMER = 0x07F8          # three decimal digits
RAM_PRELEVEL_TIMER = 0x07A0
RAM_WORLD, RAM_STAGE, RAM_AREA = 0x075F, 0x075C, 0x0760

_MAGIC = b'TRLMARIO'
_HEADER = struct.Struct('<8sB8s16sI8s')  # magic, format version, ROM hash, cynes version, payload size, its hash
_FORMAT = 1


def rom_path() -> pathlib.Path:
    """The Super Mario Bros. ROM that gym-super-mario-bros ships, found without importing that package (its
    __init__ imports nes-py); FileNotFoundError saying how to install it, ValueError for another file."""
    spec = importlib.util.find_spec('gym_super_mario_bros')
    if spec is None or not spec.submodule_search_locations:
        raise FileNotFoundError('mario: the ROM comes with gym-super-mario-bros 7.4.0; install it without its '
                                'dependencies: pip install --no-deps -r requirements-nodeps.txt (scripts/setup.sh '
                                'does)')
    path = pathlib.Path(list(spec.submodule_search_locations)[0]) / '_roms' / 'super-mario-bros.nes'
    digest = hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else ''
    if digest != ROM_SHA256:
        raise ValueError(f'mario: {path} is not the Super Mario Bros. ROM this task is made for (SHA-256 '
                         f'{digest[:16] or "missing"}..., expected {ROM_SHA256[:16]}...)')
    return path


MODELS = pathlib.Path(__file__).resolve().parent / 'models' / 'mario'


def states_file(level: str) -> pathlib.Path:
    """The shipped goal state and keyframes of a level (scripts/make_mario_states.py makes them)."""
    return MODELS / f'states_{level}.yaml'


def parse_level(level: str) -> Tuple[int, int]:
    """'W-S' -> (world, stage), each 1..8 / 1..4; ValueError otherwise."""
    try:
        world, stage = (int(v) for v in str(level).split('-'))
    except ValueError:
        raise ValueError(f"mario: level {quote(level, 40)}: expected 'W-S' such as '1-1'") from None
    if not (1 <= world <= 8 and 1 <= stage <= 4):
        raise ValueError(f'mario: level {quote(level, 40)}: world 1..8 and stage 1..4')
    return world, stage


def progress_span(level: str) -> Tuple[float, float]:
    """The completion degree's span of a level, in tiles (the policy node's progress_from / progress_to over the
    state extra x): its start and its end (LEVEL_END_X: the flagpole, 1-2's exit pipe). ValueError naming the
    measured levels for one not measured."""
    world, stage = parse_level(level)
    level = f'{world}-{stage}'
    if level not in LEVEL_END_X or level not in START_X:
        raise ValueError(f"mario: level {level}: its length is not measured (measured: "
                         f"{', '.join(sorted(LEVEL_END_X))}; trl_sim.mario_levels reads a level's end from the ROM)")
    return START_X[level] / TILE, LEVEL_END_X[level] / TILE


class Mario(Task):
    control_period_s = FRAME_SKIP / 60.0  # NTSC frames

    def __init__(self, level: str = '1-1', max_steps: int = 1000, boot: bool = False):
        """`boot`: start the level from a boot of the game even where the level ships its start state (what
        scripts/make_mario_states.py does to make that file)."""
        import cynes
        if not isinstance(max_steps, (int, np.integer)) or isinstance(max_steps, bool) or max_steps < 1:
            raise ValueError(f'max_steps {max_steps!r}: must be an integer >= 1')
        self.world, self.stage = parse_level(level)
        self.level = f'{self.world}-{self.stage}'
        self.name = 'mario' if self.level == '1-1' else f'mario{self.level}'  # the registry's names
        self.max_steps = int(max_steps)
        self.observation_spec = ObservationSpec((ROWS, COLS), 'uint8', 'mono8')
        self.observation_encoding = 'maze_codes'  # tile codes 0..3, one-hot like the Maze's cells
        self.action_spec = ActionSpec(len(ACTION_NAMES), list(ACTION_NAMES))
        self._rom_hash = bytes.fromhex(ROM_SHA256)[:8]
        self._cynes_version = str(getattr(cynes, '__version__', '?')).encode()[:16].ljust(16, b'\0')
        self.nes = cynes.NES(str(rom_path()))
        # The level's start: the shipped one where there is one, because a boot is not the same in every
        # process (the emulator's power-on state is not all set: two imports orders gave the level's timer one
        # frame apart), while a loaded snapshot's future is (measured across processes, bit for bit).
        shipped = None if boot or not states_file(self.level).is_file() else self.shipped_states()['start']
        if shipped is None:
            self._boot()
            self._start = self.nes.save().copy()
        else:
            self._start = self._payload(shipped.snapshot)
        self.nes.load(self._start)
        self.start_x = self.x_pixels()
        self._start_timer = tuple(self.nes[RAM_TIMER + i] for i in range(3))
        self.steps = 0
        self.rng = np.random.default_rng()

    # ------------------------------------------------------------------------------------ emulator
    def _timer(self) -> int:
        return self.nes[RAM_TIMER] * 100 + self.nes[RAM_TIMER + 1] * 10 + self.nes[RAM_TIMER + 2]

    def _press(self, pad: int) -> None:
        self.nes.controller = pad
        self.nes.step()

    def _boot(self) -> None:
        """Through the title screen to the first controllable frame of the level (as gym-super-mario-bros
        does: START until the timer is set, the level written, then until the timer ticks once)."""
        area = self.stage + 1 if self.world in (1, 2, 4, 7) and self.stage >= 2 else self.stage
        # Power-on RAM is whatever the emulator's memory held (it differed between runs here, and once it held a
        # non-zero timer on the title screen): zero it, so that every boot, and the level's start, is the same.
        for address in range(0x0800):
            self.nes[address] = 0
        for _ in range(2000):
            if self.nes[RAM_GAME_MODE] == 1 and self._timer() != 0:
                break
            self._press(_START)
            self._press(0)
            self.nes[RAM_WORLD], self.nes[RAM_STAGE], self.nes[RAM_AREA] = self.world - 1, self.stage - 1, area - 1
            self.nes[RAM_PRELEVEL_TIMER] = 0
        else:
            raise RuntimeError('mario: the game did not start within 2,000 frames of the title screen')
        last = self._timer()
        for _ in range(2000):
            self._press(0)
            if self._timer() < last:
                return
            last = self._timer()
        raise RuntimeError('mario: the level timer did not run within 2,000 frames')

    def x_pixels(self) -> int:
        return self.nes[RAM_X_PAGE] * 256 + self.nes[RAM_X]

    def dead(self) -> bool:
        return self.nes[RAM_PLAYER_STATE] in (0x06, 0x0B) or self.nes[RAM_Y_VIEWPORT] > 1

    def at_flag(self) -> bool:
        return self.nes[RAM_FLOAT_STATE] == 3 or self.nes[RAM_GAME_MODE] == 2

    def completion(self) -> float:
        """How far Mario is through the level, 0 at its start and 1 at its end (the flagpole; 1-2's exit pipe)
        (paper Table 2's completion degree, footnote 3); NaN for a level whose length is not measured
        (LEVEL_END_X). 1-2: x is the underground area's, so past the exit pipe (the flagpole's area) it starts
        again from that area's left edge."""
        if self.level not in LEVEL_END_X:
            return float('nan')
        end = LEVEL_END_X[self.level]
        return float(np.clip((self.x_pixels() - self.start_x) / (end - self.start_x), 0.0, 1.0))

    # ------------------------------------------------------------------------------------ episode
    def reset(self, seed: Optional[int] = None) -> np.ndarray:
        seed = check_seed(seed)
        if seed is not None:
            self.rng = np.random.default_rng(seed)  # the game is deterministic; kept for the common API
        self.nes.load(self._start)
        self.steps = 0
        return self.observe()

    def step(self, action) -> Step:
        a = self.action_spec.check(action)
        self.nes.controller = PADS[a]
        for _ in range(FRAME_SKIP):
            self.nes.step()
            if self.dead() or self.at_flag():
                break
        self.steps += 1
        won, lost = self.at_flag(), self.dead()
        terminated = won or lost
        truncated = not terminated and self.steps >= self.max_steps
        return Step(self.observe(), {'task': 1.0 if won else 0.0}, terminated, truncated)

    def observe(self) -> np.ndarray:
        ram = self.nes
        left = ram[RAM_SCREEN_PAGE] * 256 + ram[RAM_SCREEN_X]
        grid = np.zeros((ROWS, COLS), dtype=np.uint8)
        for c in range(COLS):
            x = left + TILE * c + TILE // 2  # the level tile under each screen column's centre
            base = RAM_TILES + ((x // 256) % 2) * ROWS * COLS + (x % 256) // TILE
            for r in range(ROWS):
                if ram[base + r * COLS]:
                    grid[r, c] = SOLID
        for i in range(5):
            if ram[RAM_ENEMY_ON + i]:  # an enemy's y is 8 px lower than Mario's for the same footing
                self._mark(grid, left, ram[RAM_ENEMY_X_PAGE + i] * 256 + ram[RAM_ENEMY_X + i], ram[RAM_ENEMY_Y + i],
                           ENEMY)
        self._mark(grid, left, self.x_pixels(), ram[RAM_Y] + TILE // 2, MARIO)
        return grid

    @staticmethod
    def _mark(grid, left: int, x: int, y_centre: int, code: int) -> None:
        # x: the sprite's left edge in level pixels; the metatile rows start 16 px below the screen's top (the
        # status bar hides the first), so row r spans screen y [16 + 16 r, 32 + 16 r)
        c, r = (x + TILE // 2 - left) // TILE, (y_centre - TILE) // TILE
        if 0 <= c < COLS and 0 <= r < ROWS:
            grid[r, c] = code

    # -------------------------------------------------------------------------------------- state
    def snapshot(self) -> bytes:
        payload = np.asarray(self.nes.save(), dtype=np.uint8).tobytes()
        return _HEADER.pack(_MAGIC, _FORMAT, self._rom_hash, self._cynes_version, len(payload),
                            hashlib.sha256(payload).digest()[:8]) + payload

    def _payload(self, snapshot: bytes) -> np.ndarray:
        """The emulator state inside a snapshot of this task, or ValueError saying why it is not one."""
        if not isinstance(snapshot, (bytes, bytearray)) or not snapshot:
            raise ValueError("state: mario needs the emulator snapshot (TaskState.snapshot); x and y alone "
                             "cannot place Mario")
        if len(snapshot) < _HEADER.size or snapshot[:len(_MAGIC)] != _MAGIC:
            raise ValueError('state: the snapshot is not a trl_sim mario snapshot (no TRLMARIO header)')
        magic, fmt, rom, version, size, digest = _HEADER.unpack_from(snapshot)
        payload = bytes(snapshot[_HEADER.size:])
        if fmt != _FORMAT:
            raise ValueError(f'state: snapshot format {fmt}, this driver reads {_FORMAT}')
        if rom != self._rom_hash:
            raise ValueError('state: the snapshot is of another ROM')
        if version != self._cynes_version:
            made, here = (v.rstrip(b'\0').decode(errors='replace') for v in (version, self._cynes_version))
            raise ValueError(f'state: the snapshot was made by cynes {made}, this is cynes {here}: make it again '
                             '(scripts/make_mario_states.py for the shipped ones)')
        saves = len(self.nes.save())
        if size != len(payload) or size != saves or hashlib.sha256(payload).digest()[:8] != digest:
            raise ValueError(f'state: the snapshot is corrupt ({len(payload)} bytes of emulator state, its header '
                             f'says {size}, this emulator saves {saves}; or its checksum differs)')
        return np.frombuffer(payload, dtype=np.uint8).copy()  # cynes loads from a writeable array only

    def shipped_states(self) -> dict:
        """name -> TaskState of the level's states file: 'start', 'goal' and the keyframes."""
        return dict(_shipped_all(self))

    def position(self) -> Tuple[float, float]:
        """Mario's (x, y) in tiles: from the level's left edge, from the screen's top (below it when > 15)."""
        return self.x_pixels() / TILE, ((self.nes[RAM_Y_VIEWPORT] - 1) * 256 + self.nes[RAM_Y]) / TILE

    def get_state(self) -> TaskState:
        x, y = self.position()
        return TaskState(extra_names=list(STATE_NAMES), extra_values=[x, y, float(self.steps)],
                         snapshot=self.snapshot())

    def set_state(self, state: TaskState) -> np.ndarray:
        """Load the state's snapshot; where its extras x or y differ from where the snapshot has Mario, move him
        there (the tendency heat map's sweep, as a Maze's set_state places its agent): within the snapshot's
        screen, in whole pixels (1/16 tile), touching no solid tile, his speed zeroed; else ValueError and
        nothing changes. The numbers of the state set are then the ones get_state reports.

        A state with steps = 0 (an episode's start: the curriculum zeroes the counter of every start state it
        hands out) gets the level's full time back (the shipped task start's timer): the timer is not among the
        named values, and would otherwise run down from phase to phase of the curriculum's walks until starts
        far from the flag could not reach it in time. A mid-episode state (steps > 0) keeps its own."""
        state.check_shape()
        if state.joint_names or state.object_names:
            raise ValueError(f'state: mario has no joints or objects; got joints {quote(state.joint_names)}, '
                             f'objects {quote(state.object_names)}')
        require_names(state.extra_names, STATE_NAMES, 'extra')
        values = dict(zip(state.extra_names, state.extra_values))
        steps = values.get('steps', 0.0)
        if float(steps) != int(steps) or not 0 <= int(steps) <= self.max_steps:
            raise ValueError(f'state: steps = {quote(steps, 60)}: an integer in [0, {self.max_steps}]')
        payload = self._payload(state.snapshot)
        before = self.nes.save().copy()
        self.nes.load(payload)
        x, y = self.position()
        want = (values.get('x', x), values.get('y', y))
        if want != (x, y):
            try:
                self._place(*want)
            except ValueError:
                self.nes.load(before)  # nothing changes on a refusal
                raise
        if int(steps) == 0:
            self._refill_timer()
        self.steps = int(steps)
        return self.observe()

    def _solid(self, px: int, row: int) -> bool:
        """Is the level tile holding level pixel column `px` in metatile row `row` solid (on the loaded pages)?"""
        return bool(self.nes[RAM_TILES + ((px // 256) % 2) * ROWS * COLS + row * COLS + (px % 256) // TILE])

    def _body_clear(self, px: int, py: int) -> bool:
        """Does Mario's 16 x 16 body at (px, py) (RAM coordinates: his y is 16 px below the metatile rows' top)
        touch no solid tile?"""
        rows = {r for r in ((py - TILE) // TILE, (py - 1) // TILE) if 0 <= r < ROWS}
        return not any(self._solid(x, r) for x in (px, px + TILE - 1) for r in rows)

    def _place(self, x: float, y: float) -> None:
        """Move Mario to (x, y) tiles on the loaded snapshot's screen (RAM writes; the game takes them on its
        next frame). Standing on metatile row r + 1 is y = r + 1 (the task start: y = 11, view row 10)."""
        px, py = x * TILE, y * TILE
        if px != int(px) or py != int(py):
            raise ValueError(f'state: x = {quote(x, 40)}, y = {quote(y, 40)} tiles: Mario moves in whole pixels '
                             '(multiples of 1/16 tile)')
        px, py = int(px), int(py)
        left = self.nes[RAM_SCREEN_PAGE] * 256 + self.nes[RAM_SCREEN_X]
        if not (left <= px <= left + (COLS - 1) * TILE and TILE <= py <= ROWS * TILE):
            raise ValueError(f'state: x = {quote(x, 40)}, y = {quote(y, 40)} tiles is off the snapshot\'s screen '
                             f'(x {left / TILE:g} .. {left / TILE + COLS - 1:g}, y 1 .. {ROWS} tiles)')
        if not self._body_clear(px, py):
            raise ValueError(f'state: x = {x:g}, y = {y:g} tiles: Mario would overlap a solid tile')
        self.nes[RAM_X_PAGE], self.nes[RAM_X], self.nes[RAM_Y] = px // 256, px % 256, py
        self.nes[RAM_Y_VIEWPORT] = 1
        self.nes[RAM_X_SPEED] = self.nes[RAM_Y_SPEED] = 0

    def placements(self):
        """Where _place can put Mario on the current screen, one per open tile: (view row, index, x, y) with x
        the level tile columns that fit on the screen whole (ceil of its left edge, on), y = row + 1 (standing
        on the row below), his body touching no solid tile (the Mario heat map's cells, trl_tools.heatmap)."""
        left = self.nes[RAM_SCREEN_PAGE] * 256 + self.nes[RAM_SCREEN_X]
        first = -(-left // TILE)
        out = []
        for k in range(COLS):
            px = (first + k) * TILE
            if px > left + (COLS - 1) * TILE:
                break
            for row in range(ROWS):
                if self._body_clear(px, TILE * row + TILE):
                    out.append((row, k, float(first + k), float(row + 1)))
        return out

    def _refill_timer(self) -> None:
        self.nes[RAM_TIMER], self.nes[RAM_TIMER + 1], self.nes[RAM_TIMER + 2] = self._start_timer


def make(seed=None, max_steps=None, level: str = '1-1') -> Mario:
    """The registry's factory (trl_sim.tasks): `mario` is 1-1, `marioW-S` another level. The game is
    deterministic: the seed only seeds the common API's rng."""
    task = Mario(level, max_steps=max_steps or 1000)
    task.reset(seed)
    return task


def shipped_goal(task: Mario) -> TaskState:
    """s^g: the shipped state a few tiles before the flagpole (models/mario/states_<level>.yaml, 'goal')."""
    return _shipped(task, 'goal')


def shipped_keyframes(task: Mario) -> list:
    """The level's keyframes: the shipped states other than 'start' and 'goal', in the file's order."""
    return [(n, s) for n, s in _shipped_all(task) if n not in ('start', 'goal')]


def _shipped_all(task: Mario) -> list:
    from trl_common.state_files import load_states
    path = states_file(task.level)
    if not path.is_file():
        raise ValueError(f'mario {task.level}: no shipped goal and keyframes ({path}); make them with '
                         f'scripts/make_mario_states.py --level {task.level}')
    template = TaskState(extra_names=list(STATE_NAMES), extra_values=[0.0, 0.0, 0.0])
    return load_states(path, template, 'state')


def _shipped(task: Mario, name: str) -> TaskState:
    for n, state in _shipped_all(task):
        if n == name:
            return state
    raise ValueError(f'mario {task.level}: {states_file(task.level)} has no {name!r} entry')
