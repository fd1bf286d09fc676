"""The Maze of the Tendency RL paper (App. C.1), pure Python.

Coordinates: a cell is [row, col], row 0 is the north edge and rows grow southwards, col 0 is the west edge.
The agent starts at [0, N // 2] and the exit is at [N - 1, N // 2] (the paper's [0, 50] and [100, 50] for its
100 x 100 maze, with 0-based indices). Actions: 0 = N (row - 1), 1 = S (row + 1), 2 = E (col + 1),
3 = W (col - 1); a move into a wall or off the grid leaves the agent in place. Reward 1 on reaching the exit
(terminated), else 0; an episode is truncated after `max_steps` steps.

Observation: the 9 x 9 cells around the agent (agent in the centre), uint8 codes 0 free, 1 wall, 2 exit,
3 agent, 4 outside the maze; published as a mono8 image.

Layouts: `generate_layout(n, seed)` carves a perfect maze with a randomised depth-first search over the "rooms"
(cells whose row and column are both even; passages open the wall cell between two rooms), then opens the start
and exit cells and, where either has no open neighbour, the cell towards the nearest room. Every free cell is
then reachable from the start (tested). The shipped 40 x 40 and 100 x 100 layouts (models/maze/*.txt, '#' wall,
'.' free) are `generate_layout(40, 40)` and `generate_layout(100, 100)`, saved once; any other N is generated from
a seed at start-up.

Resettable state: extras 'row', 'col' (the agent's cell) and 'steps' (steps taken in the episode).
"""
import dataclasses
import pathlib
from typing import Optional

import numpy as np

from trl_sim.task_api import (ActionSpec, ObservationSpec, Step, Task, TaskState, check_seed, quote, require_names)

FREE, WALL, EXIT, AGENT, OUTSIDE = 0, 1, 2, 3, 4
VIEW = 9
MOVES = ((-1, 0), (1, 0), (0, 1), (0, -1))
ACTION_NAMES = ['N', 'S', 'E', 'W']
MODELS = pathlib.Path(__file__).resolve().parent / 'models' / 'maze'
STATE_NAMES = ['row', 'col', 'steps']


def generate_layout(n: int, seed: int) -> np.ndarray:
    """An n x n grid of FREE / WALL, all free cells connected (see the module docstring)."""
    if not isinstance(n, (int, np.integer)) or n < 3:
        raise ValueError(f'maze size {n!r}: must be an integer >= 3')
    rng = np.random.default_rng(seed)
    grid = np.full((n, n), WALL, dtype=np.uint8)
    rooms = [(r, c) for r in range(0, n, 2) for c in range(0, n, 2)]
    start_room = (0, (n // 2) - (n // 2) % 2)
    grid[start_room] = FREE
    stack, seen = [start_room], {start_room}
    while stack:
        r, c = stack[-1]
        options = [(r + 2 * dr, c + 2 * dc, dr, dc) for dr, dc in MOVES
                   if 0 <= r + 2 * dr < n and 0 <= c + 2 * dc < n and (r + 2 * dr, c + 2 * dc) not in seen]
        if not options:
            stack.pop()
            continue
        nr, nc, dr, dc = options[int(rng.integers(len(options)))]
        grid[r + dr, c + dc] = FREE
        grid[nr, nc] = FREE
        seen.add((nr, nc))
        stack.append((nr, nc))
    assert len(seen) == len(rooms)
    for cell in (start_cell(n), exit_cell(n)):
        _open_towards_rooms(grid, cell)
    return grid


def _open_towards_rooms(grid: np.ndarray, cell) -> None:
    n = grid.shape[0]
    r, c = cell
    grid[r, c] = FREE
    if any(0 <= r + dr < n and 0 <= c + dc < n and grid[r + dr, c + dc] == FREE for dr, dc in MOVES):
        return
    # no open neighbour (an odd row or column): walk towards the nearest room until one is reached
    while grid[r, c] == FREE and not (r % 2 == 0 and c % 2 == 0):
        r, c = (r - 1, c) if r % 2 else (r, c - 1)
        grid[r, c] = FREE


def start_cell(n: int):
    return (0, n // 2)


def exit_cell(n: int):
    return (n - 1, n // 2)


def load_layout(path) -> np.ndarray:
    rows = [line.rstrip('\n') for line in pathlib.Path(path).read_text().splitlines() if line.strip()]
    n = len(rows)
    if n < 3 or any(len(row) != n for row in rows):
        raise ValueError(f'{path}: a maze file is an n x n grid (n >= 3) of "#" and "."; got {n} rows of lengths '
                         f'{sorted({len(r) for r in rows})}')
    bad = {ch for row in rows for ch in row} - {'#', '.'}
    if bad:
        raise ValueError(f'{path}: unknown characters {sorted(bad)}; use "#" (wall) and "." (free)')
    grid = np.array([[WALL if ch == '#' else FREE for ch in row] for row in rows], dtype=np.uint8)
    for name, cell in (('start', start_cell(n)), ('exit', exit_cell(n))):
        if grid[cell] != FREE:
            raise ValueError(f'{path}: the {name} cell {list(cell)} is a wall')
    return grid


def save_layout(grid: np.ndarray, path) -> None:
    pathlib.Path(path).write_text('\n'.join(''.join('#' if v == WALL else '.' for v in row) for row in grid) + '\n')


def shipped_layout(n: int) -> Optional[pathlib.Path]:
    path = MODELS / f'maze{n}.txt'
    return path if path.is_file() else None


class Maze(Task):
    def __init__(self, size: int = 40, max_steps: int = 1000, layout_seed: Optional[int] = None,
                 layout: Optional[np.ndarray] = None):
        if not isinstance(max_steps, (int, np.integer)) or max_steps < 1:
            raise ValueError(f'max_steps {max_steps!r}: must be an integer >= 1')
        if layout is None:
            shipped = shipped_layout(size) if layout_seed is None else None
            layout = load_layout(shipped) if shipped else generate_layout(size, size if layout_seed is None
                                                                          else layout_seed)
        self.grid = np.asarray(layout, dtype=np.uint8)
        self.n = self.grid.shape[0]
        self.name = f'maze{self.n}'
        self.max_steps = int(max_steps)
        self.start, self.exit = start_cell(self.n), exit_cell(self.n)
        self.observation_spec = ObservationSpec((VIEW, VIEW), 'uint8', 'mono8')
        self.observation_encoding = 'maze_codes'  # the mono8 images are cell codes 0..4: the learner one-hots them
        self.action_spec = ActionSpec(4, list(ACTION_NAMES))
        # The padded grid makes the egocentric view a plain slice.
        pad = VIEW // 2
        self._padded = np.full((self.n + 2 * pad, self.n + 2 * pad), OUTSIDE, dtype=np.uint8)
        self._padded[pad:pad + self.n, pad:pad + self.n] = self.grid
        self._padded[pad + self.exit[0], pad + self.exit[1]] = EXIT
        self.rng = np.random.default_rng()
        self.pos, self.steps = self.start, 0

    # ------------------------------------------------------------------------------------ episode
    def reset(self, seed=None) -> np.ndarray:
        seed = check_seed(seed)
        if seed is not None:
            self.rng = np.random.default_rng(seed)  # the maze is deterministic; kept for the common API
        self.pos, self.steps = self.start, 0
        return self.observe()

    def step(self, action) -> Step:
        a = self.action_spec.check(action)
        dr, dc = MOVES[a]
        r, c = self.pos[0] + dr, self.pos[1] + dc
        if 0 <= r < self.n and 0 <= c < self.n and self.grid[r, c] == FREE:
            self.pos = (r, c)
        self.steps += 1
        terminated = self.pos == self.exit
        truncated = not terminated and self.steps >= self.max_steps
        return Step(self.observe(), {'task': 1.0 if terminated else 0.0}, terminated, truncated)

    def observe(self) -> np.ndarray:
        r, c = self.pos
        view = self._padded[r:r + VIEW, c:c + VIEW].copy()
        view[VIEW // 2, VIEW // 2] = AGENT
        return view

    # -------------------------------------------------------------------------------------- state
    def get_state(self) -> TaskState:
        return TaskState(extra_names=list(STATE_NAMES),
                         extra_values=[float(self.pos[0]), float(self.pos[1]), float(self.steps)])

    def cell_state(self, row: int, col: int, steps: int = 0) -> TaskState:
        return TaskState(extra_names=list(STATE_NAMES), extra_values=[float(row), float(col), float(steps)])

    def set_state(self, state: TaskState) -> np.ndarray:
        state.check_shape()
        if state.joint_names or state.object_names:
            raise ValueError(f'state: the maze has no joints or objects; got joints {quote(state.joint_names)}, '
                             f'objects {quote(state.object_names)}')
        require_names(state.extra_names, STATE_NAMES, 'extra')  # strings, none twice, none unknown
        values = dict(zip(state.extra_names, state.extra_values))
        if 'row' not in values or 'col' not in values:
            raise ValueError("state: the maze needs extras 'row' and 'col'")
        for key, v in values.items():
            if float(v) != int(v):
                raise ValueError(f'state: {key} = {v} is not an integer')
        r, c, steps = int(values['row']), int(values['col']), int(values.get('steps', 0))
        if not (0 <= r < self.n and 0 <= c < self.n):
            raise ValueError(f'state: cell [{quote(r, 60)}, {quote(c, 60)}] is outside the {self.n} x {self.n} maze')
        if self.grid[r, c] != FREE:
            raise ValueError(f'state: cell [{r}, {c}] is a wall')
        # max_steps itself is the count after an episode's last step, which get_state reports: it comes back
        if not 0 <= steps <= self.max_steps:
            raise ValueError(f'state: steps = {quote(steps, 60)} outside [0, {self.max_steps}]')
        self.pos, self.steps = (r, c), steps  # validated whole before anything changes
        return self.observe()


@dataclasses.dataclass
class MazeFactory:
    """A picklable maker of Maze instances, one per A3C worker process."""

    size: int = 7
    max_steps: int = 100
    layout_seed: Optional[int] = None

    def __call__(self, worker_id: int = 0) -> Maze:
        return Maze(self.size, self.max_steps, self.layout_seed)


def solve(maze: Maze) -> list:
    """Scripted solver: the shortest action sequence from the agent's cell to the exit (breadth-first search)."""
    from collections import deque
    start, goal = maze.pos, maze.exit
    came = {start: None}
    queue = deque([start])
    while queue:
        cell = queue.popleft()
        if cell == goal:
            break
        for a, (dr, dc) in enumerate(MOVES):
            nxt = (cell[0] + dr, cell[1] + dc)
            if 0 <= nxt[0] < maze.n and 0 <= nxt[1] < maze.n and maze.grid[nxt] == FREE and nxt not in came:
                came[nxt] = (cell, a)
                queue.append(nxt)
    if goal not in came:
        raise ValueError(f'maze: the exit {list(goal)} cannot be reached from {list(start)}')
    actions, cell = [], goal
    while came[cell] is not None:
        cell, a = came[cell]
        actions.append(a)
    return actions[::-1]


def keyframes_file(n: int) -> pathlib.Path:
    return MODELS / f'maze{n}_keyframes.yaml'


def make_maze(size: int, seed=None, max_steps=None) -> Maze:
    """The registry's factory for mazeN (trl_sim.tasks): shipped layouts for 40 and 100, generated from `seed`
    otherwise. Paper App. C gives no step limit; 10 N^2 steps let a random walk cover a small maze."""
    return Maze(size, max_steps=max_steps or 10 * size * size, layout_seed=seed if size not in (40, 100) else None)


def load_keyframes(maze: Maze, path=None) -> list:
    """Keyframes of a maze: a trl_common.state_files list ({name, extras: {row, col}}), each checked by placing it."""
    from trl_common.state_files import load_states
    path = pathlib.Path(path or keyframes_file(maze.n))
    out = []
    for i, (name, state) in enumerate(load_states(path, maze.cell_state(*maze.start), 'keyframe')):
        try:
            maze.set_state(state)
        except ValueError as exc:
            raise ValueError(f'{path}: keyframe {i} ({name}): {exc}') from exc
        out.append((name, state))
    return out


def _solution_path(maze: Maze) -> list:
    """The cells of the shortest path from the start to the exit, both included (the agent's cell is kept)."""
    saved = maze.pos
    maze.pos = maze.start
    try:
        path, cell = [maze.start], maze.start
        for a in solve(maze):
            cell = (cell[0] + MOVES[a][0], cell[1] + MOVES[a][1])
            path.append(cell)
    finally:
        maze.pos = saved
    return path


def path_keyframes(maze: Maze, count: int) -> list:
    """`count` keyframes along the shortest path from the start to the exit, the k-th at k / (count + 1) of its
    L steps (cell index round(k L / (count + 1))), as a demonstrator passing through would give them: how the
    shipped maze100 set is placed (1/9 ... 8/9 of the way). For the keyframes experiment on layouts that ship
    none. Returns [(name, TaskState)] as load_keyframes does; ValueError for count < 1 or a path too short to
    hold `count` distinct cells between its ends."""
    if count < 1:
        raise ValueError(f'path_keyframes: count = {count}, must be >= 1')
    path = _solution_path(maze)
    steps = len(path) - 1
    if steps < count + 1:
        raise ValueError(f'{maze.name}: the shortest path has {steps} steps, too short for {count} keyframes')
    out = []
    for k in range(1, count + 1):
        r, c = path[int(round(k * steps / (count + 1)))]
        out.append((f'{k}/{count + 1} of the way', maze.cell_state(r, c)))
    return out


def misleading_keyframes(maze: Maze, count: int, min_apart: Optional[int] = None, before_exit: bool = False) -> list:
    """`count` misleading keyframes for the keyframes experiment (paper Fig. 6, 10): states on a detour, the free
    cells farthest (in steps through the maze) from the shortest path between the start and the exit, so
    deep in dead ends. Picked greedily, farthest first, each at least `min_apart` cells (Manhattan; default
    n / 4) from those already picked. `before_exit`: only cells a walk can reach without passing the exit (a
    demonstrator's detour, `demonstration`); by default any (maze11's farthest lie beyond its exit). Returns
    [(name, TaskState)] as load_keyframes does; ValueError when the maze has too few such cells."""
    path = _solution_path(maze)
    came = _routes_from_path(maze, path[:-1] if before_exit else path, blocked=maze.exit if before_exit else None)
    distance = {}
    for cell in came:  # each cell's steps to its nearest path cell
        d, c = 0, cell
        while came[c] is not None:
            d, c = d + 1, came[c]
        distance[cell] = d
    apart = max(1, maze.n // 4) if min_apart is None else min_apart
    picked = []
    for cell in sorted((c for c, d in distance.items() if d > 0), key=lambda c: (-distance[c], c)):
        if all(abs(cell[0] - p[0]) + abs(cell[1] - p[1]) >= apart for p in picked):
            picked.append(cell)
            if len(picked) == count:
                break
    if len(picked) < count:
        raise ValueError(f'{maze.name}: only {len(picked)} detour cells {apart} apart, {count} asked for')
    return [(f'misleading{i}_row{r}_col{c}_{distance[(r, c)]}_steps_off_path', maze.cell_state(r, c))
            for i, (r, c) in enumerate(picked)]


def _routes_from_path(maze: Maze, path: list, blocked=None) -> dict:
    """Breadth-first from every cell of `path` at once: each free cell -> the cell before it on a shortest
    route from its nearest path cell (path cells -> None); a route never enters the cell `blocked`."""
    from collections import deque
    came = {c: None for c in path}
    queue = deque(path)
    while queue:
        cell = queue.popleft()
        for dr, dc in MOVES:
            nxt = (cell[0] + dr, cell[1] + dc)
            if 0 <= nxt[0] < maze.n and 0 <= nxt[1] < maze.n and maze.grid[nxt] == FREE and nxt not in came \
                    and nxt != blocked:
                came[nxt] = cell
                queue.append(nxt)
    return came


def demonstration(maze: Maze, detours=()) -> list:
    """A demonstrator's trajectory as task states, one per cell it passes (paper Fig. 6's demonstrations): the
    shortest path from the start to the exit, or, with `detours` (cells off that path, such as
    misleading_keyframes' dead ends), the same path with a side trip to each: from the path cell nearest the
    detour cell, by a shortest route there and back the same way, in the order the path passes those cells (an
    *unreasonable* demonstration: it visits the detour cells, and its misleading keyframes are states of it).
    Every state has steps 0 (a start there gets a whole episode). Returns [(name, TaskState)] as
    load_keyframes does; ValueError for a detour cell that is a wall, outside or unreachable."""
    path = _solution_path(maze)
    came = _routes_from_path(maze, path[:-1], blocked=maze.exit)  # a demonstrator at the exit is done
    trips = {}
    for cell in (tuple(int(v) for v in d) for d in detours):  # [row, col] each
        if cell not in came:
            raise ValueError(f'{maze.name}: detour cell {list(cell)} is not a free cell a walk from the start '
                             f'reaches before the exit')
        route = [cell]
        while came[route[-1]] is not None:
            route.append(came[route[-1]])
        branch = route[-1]            # the path cell the side trip leaves from and comes back to
        out = route[::-1][1:]         # branch -> ... -> cell, without the branch itself
        trips.setdefault(branch, []).append(out + out[::-1][1:] + [branch])
    walk = []
    for cell in path:
        walk.append(cell)
        for trip in trips.get(cell, []):
            walk.extend(trip)
    kind = f'with {sum(map(len, trips.values()))} detour(s)' if trips else 'shortest path'
    return [(f'{kind}: step {t} of {len(walk) - 1}, row {r} col {c}', maze.cell_state(r, c))
            for t, (r, c) in enumerate(walk)]
