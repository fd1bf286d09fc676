"""Tendency heat maps (the paper's Fig. 5, 7 and 13), without ROS: which states to ask the classifier about,
and the figure. The ROS side (trl_tools.ros.heatmap_run) places each state on a sim node (set_state), takes the
observation it answers with, and asks the run's tendency node (~/evaluate) for T(O) and P(success | O).

Grids:
- a maze: every free cell (row, col), an episode's start (steps 0);
- conveyance: the crane over its rails (crane_x, crane_y, `n` x `n` points) at one height (crane_z, default the
  task start's), in two panels: the gripper open and closed (fingers and `grip` set alike; the crane's target is
  where the crane is, so the state is at rest);
- mario (Fig. 5): Mario on every open tile of one screen (`--at NAME`: the shipped state whose screen, default
  the level's start; trl_sim.mario's placements: his body touching no solid tile), the rest of the game as in
  that state;
- any MuJoCo task: one or two joint axes, NAME=LO:HI:N each (`--grid`), other joints as at the task start, and
  NAME=VALUE fixes (`--fix`, joints or extras). A value outside a joint's range (or a cell outside the maze) is
  refused, naming the bound.
The phases' start states (phase_states.csv) are drawn on top as points, where they have the plotted axes.
"""
import csv
import dataclasses
import pathlib
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from trl_common.task_types import TaskState

FREE = 0  # trl_sim.maze's free cell code


@dataclasses.dataclass
class Axis:
    name: str
    lo: float
    hi: float
    n: int

    def values(self) -> np.ndarray:
        return np.linspace(self.lo, self.hi, self.n)


@dataclasses.dataclass
class Panel:
    """One heat map: its title, axes (x, then y; one axis: a strip), and one state per cell, row-major (y, x)."""

    title: str
    axes: List[Axis]
    states: List[TaskState]
    cells: Optional[List[Tuple[int, int]]] = None  # a maze: the (row, col) of each state (walls stay empty)


def parse_axis(text: str) -> Axis:
    """'crane_x=-0.5:0.5:21' -> Axis; ValueError naming what is wrong."""
    try:
        name, spec = text.split('=', 1)
        lo, hi, n = spec.split(':')
        axis = Axis(name.strip(), float(lo), float(hi), int(n))
    except ValueError:
        raise ValueError(f'--grid {text!r}: NAME=LO:HI:N (e.g. crane_x=-0.5:0.5:21)') from None
    if not axis.name or axis.n < 2 or not axis.lo < axis.hi:
        raise ValueError(f'--grid {text!r}: needs a name, LO < HI and N >= 2')
    return axis


def parse_fix(text: str) -> Tuple[str, float]:
    try:
        name, value = text.split('=', 1)
        return name.strip(), float(value)
    except ValueError:
        raise ValueError(f'--fix {text!r}: NAME=VALUE (a joint or an extra)') from None


def _with(state: TaskState, values: Dict[str, float]) -> TaskState:
    """`state` with some joints and extras changed (velocities 0: a state at rest)."""
    joints = [values.get(n, v) for n, v in zip(state.joint_names, state.joint_positions)]
    extras = [values.get(n, v) for n, v in zip(state.extra_names, state.extra_values)]
    return TaskState(list(state.joint_names), joints, [0.0] * len(joints), list(state.object_names),
                     [list(p) for p in state.object_poses], list(state.extra_names), extras,
                     [[0.0] * 6 for _ in state.object_names], bytes(state.snapshot))


def maze_panel(grid: np.ndarray, template: TaskState) -> Panel:
    """Every free cell of the maze, at an episode's start."""
    n_rows, n_cols = grid.shape
    cells = [(int(r), int(c)) for r, c in np.argwhere(grid == FREE)]
    states = [_with(template, {'row': float(r), 'col': float(c), 'steps': 0.0}) for r, c in cells]
    return Panel('every free cell', [Axis('col', 0, n_cols - 1, n_cols), Axis('row', 0, n_rows - 1, n_rows)],
                 states, cells)


def mario_panel(placements: Sequence[Tuple[int, int, float, float]], template: TaskState, title: str) -> Panel:
    """Paper Fig. 5: Mario placed on every open tile of one screen (`placements`: trl_sim.mario's
    Mario.placements(), (view row, column index, x, y) in tiles), the rest of the game as in `template`; x in
    level tiles, y = the row he stands on (from the screen's top)."""
    if not placements:
        raise ValueError('mario heat map: no open tile on the screen')
    cells = [(int(r), int(k)) for r, k, _, _ in placements]
    first = min(x - k for _, k, x, _ in placements)
    n_cols = max(k for _, k, _, _ in placements) + 1
    states = [_with(template, {'x': x, 'y': y, 'steps': 0.0}) for _, _, x, y in placements]
    return Panel(title, [Axis('x', first, first + n_cols - 1, n_cols), Axis('y', 1.0, 13.0, 13)], states, cells)


def joint_ranges(model) -> Dict[str, Tuple[float, float]]:
    """name -> (lo, hi) of every limited joint of a MuJoCo model."""
    out = {}
    for j in range(model.njnt):
        if model.jnt_limited[j]:
            out[model.joint(j).name] = (float(model.jnt_range[j][0]), float(model.jnt_range[j][1]))
    return out


def check_axes(axes: Sequence[Axis], template: TaskState, ranges: Dict[str, Tuple[float, float]]) -> None:
    """Each axis a joint of the state (or an extra), within the joint's range: else ValueError naming the bound."""
    known = set(template.joint_names) | set(template.extra_names)
    for a in axes:
        if a.name not in known:
            raise ValueError(f'--grid {a.name}: not a joint or extra of the task (joints {template.joint_names}, '
                             f'extras {template.extra_names})')
        if a.name in ranges:
            lo, hi = ranges[a.name]
            if a.lo < lo - 1e-9:
                raise ValueError(f'--grid {a.name}={a.lo:g}:{a.hi:g}: below the joint\'s lower bound {lo:g}')
            if a.hi > hi + 1e-9:
                raise ValueError(f'--grid {a.name}={a.lo:g}:{a.hi:g}: above the joint\'s upper bound {hi:g}')


def axes_panel(title: str, axes: Sequence[Axis], template: TaskState, fixed: Dict[str, float],
               follow: Dict[str, str] = None) -> Panel:
    """States on a grid of 1 or 2 axes (y outer, x inner), `fixed` values set in each; `follow`: an extra that
    takes an axis' value (the crane's target follows the crane)."""
    if not 1 <= len(axes) <= 2:
        raise ValueError(f'--grid: one or two axes, got {len(axes)}')
    follow = follow or {}
    xs = axes[0].values()
    ys = axes[1].values() if len(axes) == 2 else [None]
    states = []
    for y in ys:
        for x in xs:
            values = dict(fixed, **{axes[0].name: float(x)})
            if y is not None:
                values[axes[1].name] = float(y)
            values.update({extra: values[axis] for extra, axis in follow.items() if axis in values})
            states.append(_with(template, values))
    return Panel(title, list(axes), states)


def conveyance_panels(template: TaskState, ranges: Dict[str, Tuple[float, float]], n: int = 25,
                      height: Optional[float] = None, axes: Sequence[Axis] = ()) -> List[Panel]:
    """Fig. 7 / 13: the crane over its rails at one height, the gripper open and closed."""
    z = dict(zip(template.joint_names, template.joint_positions))['crane_z'] if height is None else height
    axes = list(axes) or [Axis('crane_x', *ranges['crane_x'], n), Axis('crane_y', *ranges['crane_y'], n)]
    check_axes(axes + [Axis('crane_z', z, z + 1e-9, 2)], template, ranges)
    follow = {'target_x': 'crane_x', 'target_y': 'crane_y', 'target_z': 'crane_z'}
    fingers = [name for name in template.joint_names if name.startswith('finger_')]
    panels = []
    for title, grip, finger in (('gripper open', 0.0, 0.0), ('gripper closed', 1.0, ranges[fingers[0]][1])):
        fixed = {'crane_z': z, 'grip': grip, **{f: finger for f in fingers}}
        panels.append(axes_panel(f'{title}, crane_z = {z:.2f} m', axes, template, fixed, follow))
    return panels


def phase_points(run_dir: pathlib.Path, x: str, y: Optional[str]) -> List[Tuple[int, float, float]]:
    """(phase, x, y) of the phases' start states that have those columns (phase_states.csv)."""
    path = run_dir / 'phase_states.csv'
    if not path.exists():
        return []
    with open(path, newline='') as f:
        rows = list(csv.DictReader(f))
    if not rows or x not in rows[0] or (y is not None and y not in rows[0]):
        return []
    return [(int(r['phase_index']), float(r[x]), float(r[y]) if y else 0.0) for r in rows]


def write_csv(path: pathlib.Path, panels: Sequence[Panel], results: Sequence[Tuple[np.ndarray, np.ndarray]]):
    """One row per state: panel, the axes' values, P(success | O), T(O)."""
    with open(path, 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(['panel', 'x_name', 'x', 'y_name', 'y', 'probability', 'hint'])
        for panel, (probs, hints) in zip(panels, results):
            for i, (p, h) in enumerate(zip(probs, hints)):
                x, y = _coords(panel, i)
                w.writerow([panel.title, panel.axes[0].name, f'{x:g}', panel.axes[1].name if len(panel.axes) > 1
                            else '', '' if y is None else f'{y:g}', f'{p:.6f}', f'{h:.6f}'])


def _coords(panel: Panel, i: int):
    if panel.cells is not None:  # the cell's (col, row) on the axes (a maze's axes count cells from 0)
        r, c = panel.cells[i]
        return float(panel.axes[0].values()[c]), float(panel.axes[1].values()[r])
    nx = panel.axes[0].n
    x = panel.axes[0].values()[i % nx]
    y = panel.axes[1].values()[i // nx] if len(panel.axes) > 1 else None
    return float(x), y


def value_grid(panel: Panel, values: np.ndarray) -> np.ndarray:
    """The panel's values as an image (rows: y, cols: x); a maze's walls are NaN."""
    if panel.cells is not None:
        out = np.full((panel.axes[1].n, panel.axes[0].n), np.nan)
        for (r, c), v in zip(panel.cells, values):
            out[r, c] = v
        return out
    ny = panel.axes[1].n if len(panel.axes) > 1 else 1
    return np.asarray(values, float).reshape(ny, panel.axes[0].n)


def draw(path: pathlib.Path, panels: Sequence[Panel], hints: Sequence[np.ndarray], points, title: str):
    """The heat maps of T(O) in [-1, 1] side by side (PNG and SVG), phases' start states on top."""
    from trl_tools.plots import pyplot, save_png_svg
    plt = pyplot()
    fig, axs = plt.subplots(1, len(panels), figsize=(6.2 * len(panels), 5.4), squeeze=False)
    for ax, panel, h in zip(axs[0], panels, hints):
        img = value_grid(panel, h)
        xa = panel.axes[0]
        ya = panel.axes[1] if len(panel.axes) > 1 else Axis('', 0, 1, 2)
        dx, dy = (xa.hi - xa.lo) / max(1, xa.n - 1) / 2, (ya.hi - ya.lo) / max(1, ya.n - 1) / 2
        if panel.cells is not None:  # a maze: row 0 at the top, walls dark
            ax.set_facecolor('0.25')
            shown = ax.imshow(img, cmap='coolwarm', vmin=-1, vmax=1, origin='upper', interpolation='nearest',
                              extent=(xa.lo - dx, xa.hi + dx, ya.hi + dy, ya.lo - dy))
            import matplotlib.ticker
            ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
            ax.yaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
        else:
            shown = ax.imshow(img, cmap='coolwarm', vmin=-1, vmax=1, origin='lower', interpolation='nearest',
                              extent=(xa.lo - dx, xa.hi + dx, ya.lo - dy, ya.hi + dy), aspect='auto')
        if points:
            limits = ax.get_xlim(), ax.get_ylim()
            ax.scatter([p[1] for p in points], [p[2] for p in points], c=[p[0] for p in points], cmap='viridis',
                       s=10, edgecolors='white', linewidths=0.3, label='phase start states')
            ax.set_xlim(*limits[0])  # the map's part of the task (Mario: one screen of the level)
            ax.set_ylim(*limits[1])
            ax.legend(loc='upper right', fontsize=7)
        ax.set_xlabel(xa.name)
        ax.set_ylabel(ya.name)
        ax.set_title(panel.title, fontsize=10)
        fig.colorbar(shown, ax=ax, fraction=0.046, pad=0.04).set_label('tendency hint T(O)')
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    written = save_png_svg(fig, pathlib.Path(path), dpi=110)
    plt.close(fig)
    return written
