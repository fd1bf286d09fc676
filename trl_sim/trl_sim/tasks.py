"""Task names -> task instances. `mazeN` is an N x N maze (shipped layout for 40 and 100, generated otherwise)."""
import re
from typing import Optional

from trl_sim.maze import Maze

KNOWN = ('maze7', 'maze40', 'maze100', 'mazeN (any N >= 3)', 'grasp', 'conveyance', 'pick_and_place')


def make_task(name: str, seed: Optional[int] = None, max_steps: Optional[int] = None):
    match = re.fullmatch(r'maze(\d+)', name or '')
    if match:
        size = int(match.group(1))
        if size < 3:
            raise ValueError(f"task '{name}': a maze needs N >= 3")
        # Paper App. C gives no step limit; 10 N^2 steps let a random walk cover a small maze.
        return Maze(size, max_steps=max_steps or 10 * size * size, layout_seed=seed if size not in (40, 100) else None)
    if name in ('grasp', 'conveyance', 'pick_and_place'):
        # MuJoCo is imported only for MuJoCo tasks
        if name == 'grasp':
            from trl_sim.grasp import Grasp as cls
        elif name == 'conveyance':
            from trl_sim.conveyance import Conveyance as cls
        else:
            from trl_sim.pick_and_place import PickAndPlace as cls
        task = cls(max_steps=max_steps) if max_steps else cls()
        task.reset(seed)
        return task
    raise ValueError(f"unknown task '{name}'; known tasks: {', '.join(KNOWN)}")
