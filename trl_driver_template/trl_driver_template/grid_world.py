"""The robot of the template driver (no rclpy): a base that drives on a grid of cells, with its own names.

This stands for your robot. Its state is what `get_state` reports and `set_state` must be able to restore:
here the joints `base_x` and `base_y` (the cell, as JointState positions) and one episode counter, `elapsed`
(steps taken in the episode: the driver names it in its task spec's `episode_counters`, so that the curriculum
zeroes it in every start state and leaves it out of the kernel). A real robot's get_state reads its encoders;
its set_state drives there and returns when it arrived, or refuses.

Layout: rows of '.' (free), '#' (wall), 'S' (the task start) and 'G' (the goal cell: reaching it ends the episode
with reward 1). Actions: 0 north, 1 south, 2 east, 3 west; into a wall or off the grid the base stays.
Observation: a 9 x 9 grey image centred on the base (mono8): free 255, wall 0, base 128, goal 200, outside 60.
"""
import math
from typing import List, Sequence, Tuple

import numpy as np

MOVES = ((-1, 0), (1, 0), (0, 1), (0, -1))
ACTION_NAMES = ('north', 'south', 'east', 'west')
JOINTS = ('base_x', 'base_y')
COUNTER = 'elapsed'
VIEW = 9
FREE, WALL, BASE, GOAL, OUTSIDE = 255, 0, 128, 200, 60

DEFAULT_LAYOUT = (
    'S..#...',
    '.#.#.#.',
    '.#...#.',
    '.####..',
    '...#.#.',
    '.#...#G',
)


class GridRobot:
    def __init__(self, layout: Sequence[str] = DEFAULT_LAYOUT, max_steps: int = 60):
        rows = [str(r) for r in layout]
        if not rows or any(len(r) != len(rows[0]) for r in rows) or set(''.join(rows)) - set('.#SG'):
            raise ValueError("layout: equal rows of '.', '#', 'S' and 'G'")
        if ''.join(rows).count('S') != 1 or ''.join(rows).count('G') != 1:
            raise ValueError("layout: one 'S' (the task start) and one 'G' (the goal)")
        if max_steps < 1:
            raise ValueError(f'max_steps = {max_steps}: must be >= 1')
        self.rows, self.cols, self.max_steps = len(rows), len(rows[0]), int(max_steps)
        self.walls = np.array([[c == '#' for c in r] for r in rows])
        self.start = next((i, r.index('S')) for i, r in enumerate(rows) if 'S' in r)
        self.goal = next((i, r.index('G')) for i, r in enumerate(rows) if 'G' in r)
        self.cell, self.elapsed = self.start, 0

    # ----------------------------------------------------------------------------- the task
    def reset(self) -> np.ndarray:
        self.cell, self.elapsed = self.start, 0
        return self.observe()

    def step(self, action: int) -> Tuple[np.ndarray, float, bool, bool]:
        """(observation, task reward, terminated, truncated); ValueError for an action out of range (nothing
        moves)."""
        if isinstance(action, bool) or not isinstance(action, (int, np.integer)) or not 0 <= action < len(MOVES):
            raise ValueError(f'action {action!r} out of range [0, {len(MOVES)}) '
                             f'({", ".join(f"{i}={n}" for i, n in enumerate(ACTION_NAMES))})')
        r, c = self.cell[0] + MOVES[action][0], self.cell[1] + MOVES[action][1]
        if self._free(r, c):
            self.cell = (r, c)
        self.elapsed += 1
        terminated = self.cell == self.goal
        truncated = not terminated and self.elapsed >= self.max_steps
        return self.observe(), 1.0 if terminated else 0.0, terminated, truncated

    def observe(self) -> np.ndarray:
        view = np.full((VIEW, VIEW), OUTSIDE, dtype=np.uint8)
        for i in range(VIEW):
            for j in range(VIEW):
                r, c = self.cell[0] + i - VIEW // 2, self.cell[1] + j - VIEW // 2
                if 0 <= r < self.rows and 0 <= c < self.cols:
                    view[i, j] = WALL if self.walls[r, c] else GOAL if (r, c) == self.goal else FREE
        view[VIEW // 2, VIEW // 2] = BASE
        return view

    # ----------------------------------------------------------------------------- the state
    def get_state(self) -> Tuple[List[str], List[float], List[str], List[float]]:
        """(joint names, positions, extra names, extra values)."""
        return list(JOINTS), [float(self.cell[0]), float(self.cell[1])], [COUNTER], [float(self.elapsed)]

    def set_state(self, joint_names, positions, extra_names, extra_values) -> np.ndarray:
        """Place the base; ValueError naming the problem, and then nothing changes: unknown or missing names,
        lengths that differ, values that are not finite integers, a wall or a cell off the grid."""
        if len(joint_names) != len(positions) or len(extra_names) != len(extra_values):
            raise ValueError(f'{len(joint_names)} joint names for {len(positions)} positions, {len(extra_names)} '
                             f'extra names for {len(extra_values)} values')
        joints = dict(zip(joint_names, positions))
        if set(joints) != set(JOINTS) or len(joints) != len(joint_names):
            raise ValueError(f'joints {list(joint_names)}: this robot has exactly {list(JOINTS)}')
        extras = dict(zip(extra_names, extra_values))
        if set(extras) - {COUNTER}:
            raise ValueError(f'extras {sorted(set(extras) - {COUNTER})}: unknown; this robot has {COUNTER!r}')
        values = [joints['base_x'], joints['base_y'], extras.get(COUNTER, 0.0)]
        if not all(math.isfinite(v) and float(v) == int(v) for v in values):
            raise ValueError(f'state {values}: cells and the counter are finite integers')
        r, c, elapsed = (int(v) for v in values)
        if not self._free(r, c):
            raise ValueError(f'cell ({r}, {c}) is a wall or off the {self.rows} x {self.cols} grid')
        if not 0 <= elapsed <= self.max_steps:
            raise ValueError(f'{COUNTER} = {elapsed}: outside [0, {self.max_steps}]')
        self.cell, self.elapsed = (r, c), elapsed
        return self.observe()

    def _free(self, r: int, c: int) -> bool:
        return 0 <= r < self.rows and 0 <= c < self.cols and not self.walls[r, c]
