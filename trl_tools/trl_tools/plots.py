"""The run folder's figures, drawn with matplotlib (PNG, and SVG for papers).

learning_curve.png/.svg: against env steps, the success of the last 50 training episodes (every start state:
the curriculum's and the task's), the task-start success (task_start_eval.csv, the measure of the paper's figures)
and the mastery threshold, with a dotted line and the phase's number where each phase began.

phase_scatter.png/.svg: the start states of every phase, coloured by phase (a colour bar), as the paper's Fig. 5
and Fig. 10 show them. Mazes plot (col, row) cells over the maze's walls, row 0 at the top, integer cell ticks,
the task start and the goal marked; MuJoCo tasks plot their first object's x, y over an orthographic top view
of the workspace rendered from the task's model. A run whose task the figures cannot rebuild (a robot driver's)
gets plain axes.
"""
import csv
import pathlib
from typing import List, Optional, Sequence, Tuple

import numpy as np

from trl_learning.training_stats import read_metrics

WINDOW = 50  # episodes in the curriculum-start success rate


def pyplot():
    import matplotlib
    matplotlib.use('Agg')  # files only, no display
    from matplotlib import pyplot as plt
    return plt


def save_png_svg(fig, path: pathlib.Path, dpi: int = 120) -> List[pathlib.Path]:
    """`fig` as path.png and path.svg."""
    written = []
    for ext in ('png', 'svg'):
        out = path.with_suffix(f'.{ext}')
        fig.savefig(out, dpi=dpi)
        written.append(out)
    return written


def _steps_axis(ax):
    import matplotlib.ticker
    ax.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f'{v:,.0f}'))
    ax.set_xlabel('env steps')


def rolling_success(metrics: Sequence[dict], window: int = WINDOW) -> Tuple[np.ndarray, np.ndarray]:
    """(env steps, success rate of the last `window` episodes) at every reported episode."""
    steps = np.array([r['env_steps'] for r in metrics], float)
    success = np.array([r['success'] for r in metrics], float)
    csum = np.cumsum(np.insert(success, 0, 0))
    n = np.arange(1, len(success) + 1)
    lo = np.maximum(0, n - window)
    return steps, (csum[n] - csum[lo]) / np.maximum(1, n - lo)


def learning_curve(metrics: Sequence[dict], phase_starts: Sequence[Tuple[int, float]], path,
                   task_start: Sequence[Tuple[int, float]] = (), threshold: Optional[float] = None,
                   window: int = WINDOW, progress: Sequence[Tuple[int, float]] = ()) -> List[pathlib.Path]:
    """`phase_starts`: (phase index, env steps where it began); `task_start`: (env steps, success rate) of the
    task-start evaluations; `progress`: (env steps, their mean progress), where the task measures it (Mario's
    completion degree)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.6))
    if len(metrics):
        steps, rate = rolling_success(metrics, window)
        ax.plot(steps, rate, color='tab:blue', linewidth=1.5,
                label=f'training episodes (every start): success of the last {window}')
    if task_start:
        xs, ys = zip(*task_start)
        ax.plot(xs, ys, color='tab:orange', marker='o', markersize=3, linewidth=1.5,
                label='task start: success of the evaluations')
    if progress:
        xs, ys = zip(*progress)
        ax.plot(xs, ys, color='tab:green', marker='s', markersize=3, linewidth=1.5,
                label='task start: mean progress of the evaluations (completion degree)')
    if threshold is not None:
        ax.axhline(threshold, color='grey', linestyle=':', linewidth=1, label=f'mastery threshold ({threshold:.0%})')
    for i, (phase, at) in enumerate(phase_starts):
        ax.axvline(at, color='lightgrey', linestyle='--', linewidth=0.8,
                   label='a phase begins (its number at the top)' if i == 0 else None)
        ax.text(at, 1.03, str(phase), ha='center', va='bottom', fontsize=7, color='dimgrey')
    _steps_axis(ax)
    ax.set_ylabel('success rate' + (' / progress' if progress else ''))
    ax.set_ylim(-0.02, 1.08)
    ax.set_title('learning curve', loc='left')
    ax.legend(loc='best', fontsize=8)
    fig.tight_layout()
    written = save_png_svg(fig, pathlib.Path(path))
    plt.close(fig)
    return written


def phase_scatter(points: Sequence[Tuple[int, float, float]], xlabel: str, ylabel: str, path, background=None,
                  marks: Sequence[Tuple[str, float, float]] = (), cells: bool = False) -> List[pathlib.Path]:
    """`points`: (phase index, x, y). `background`: None, ('maze', grid) (walls where grid != 0; cells are
    (col, row)) or ('image', rgb, (xmin, xmax, ymin, ymax)) in the points' units. `cells`: integer ticks, row 0 at
    the top. `marks`: (label, x, y) stars (task start, goal)."""
    import matplotlib.ticker
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 6))
    if background is not None and background[0] == 'maze':
        grid = np.asarray(background[1])
        ax.imshow(grid != 0, cmap='Greys', vmin=0, vmax=1.6, origin='upper', interpolation='nearest',
                  extent=(-0.5, grid.shape[1] - 0.5, grid.shape[0] - 0.5, -0.5))
    elif background is not None and background[0] == 'image':
        ax.imshow(background[1], origin='upper', extent=background[2], interpolation='bilinear')
    phases = sorted({p[0] for p in points})
    if points:
        rng = np.random.default_rng(0)  # cells hold many starts: a little jitter shows how many
        jitter = rng.uniform(-0.25, 0.25, (len(points), 2)) if cells else np.zeros((len(points), 2))
        xs = np.array([p[1] for p in points]) + jitter[:, 0]
        ys = np.array([p[2] for p in points]) + jitter[:, 1]
        sc = ax.scatter(xs, ys, c=[p[0] for p in points], cmap='viridis', s=12, vmin=min(phases),
                        vmax=max(max(phases), min(phases) + 1), edgecolors='none')
        bar = fig.colorbar(sc, ax=ax, fraction=0.046, pad=0.04)
        bar.set_label('phase')
        bar.locator = matplotlib.ticker.MaxNLocator(integer=True)
        bar.update_ticks()
    for label, x, y in marks:
        ax.scatter([x], [y], marker='*', s=160, color='crimson', edgecolors='white', zorder=3)
        ax.annotate(label, (x, y), xytext=(6, 6), textcoords='offset points', fontsize=8, color='crimson')
    if cells:
        for axis in (ax.xaxis, ax.yaxis):
            axis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
        if background is None or background[0] != 'maze':
            ax.invert_yaxis()
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_aspect('equal', adjustable='box')
    ax.set_title('start states by phase', loc='left')
    fig.tight_layout()
    written = save_png_svg(fig, pathlib.Path(path))
    plt.close(fig)
    return written


def top_view(task, extent: Tuple[float, float, float, float], size: int = 400) -> np.ndarray:
    """An orthographic image of a MuJoCo task's workspace from above, covering x in [xmin, xmax] (left to
    right) and y in [ymin, ymax] (bottom to top), for the scatter's background."""
    import mujoco
    xmin, xmax, ymin, ymax = extent
    span = max(xmax - xmin, ymax - ymin)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = [(xmin + xmax) / 2, (ymin + ymax) / 2, 0.0]
    cam.distance, cam.elevation, cam.azimuth = 3.0 * span + 1.0, -90.0, 90.0  # from above, +y up in the image
    cam.orthographic = 1
    model, g = task.model, task.model.vis.global_
    saved = g.fovy, g.offwidth, g.offheight
    # orthographic: fovy is the view's height in metres; the task's buffer fits its own small images only
    g.fovy, g.offwidth, g.offheight = span, max(g.offwidth, size), max(g.offheight, size)
    try:
        with mujoco.Renderer(model, height=size, width=size) as renderer:
            renderer.update_scene(task.data, camera=cam)
            return renderer.render()
    finally:
        g.fovy, g.offwidth, g.offheight = saved


def _read_csv(path) -> List[dict]:
    with open(path, newline='') as f:
        return list(csv.DictReader(f))


def _run_task(run_dir: pathlib.Path):
    """The run's trl_sim task, as its sim nodes made it (None: a robot driver's run, or no readable config)."""
    try:
        from trl_tools import launch_plan
        cfg = launch_plan.read_run_config(run_dir)
        if launch_plan.external(cfg):
            return None
        from trl_sim.sim_config import SimNodeConfig
        from trl_sim.tasks import make_task
        sim = cfg.typed(SimNodeConfig, 'sim_node')
        return make_task(sim.task, seed=None if sim.seed < 0 else sim.seed)
    except Exception:  # noqa: B902 (figures never fail a run: without the task, plain axes)
        return None


def _threshold(run_dir: pathlib.Path) -> Optional[float]:
    try:
        from trl_tools import launch_plan
        return launch_plan.mastery_threshold(launch_plan.read_run_config(run_dir))
    except Exception:  # noqa: B902
        return None


def write_run_plots(run_dir) -> List[pathlib.Path]:
    from trl_learning.task_start_eval import CURVE_FILE, read_curve
    run_dir = pathlib.Path(run_dir)
    written = []
    phases = _read_csv(run_dir / 'phase_states.csv') if (run_dir / 'phase_states.csv').exists() else []
    metrics_path = run_dir / 'metrics.csv'
    if metrics_path.exists():
        metrics = read_metrics(metrics_path)
        # where a phase began, in env steps: the first episode reported with that phase index
        first = {}
        for r in metrics:
            first.setdefault(int(r['phase_index']), r['env_steps'])
        points = read_curve(run_dir / CURVE_FILE)
        curve = [(p.env_steps, p.success_rate) for p in points]
        progress = [(p.env_steps, p.mean_progress) for p in points if not np.isnan(p.mean_progress)]
        written += learning_curve(metrics, [(k, v) for k, v in sorted(first.items()) if k > 1],
                                  run_dir / 'learning_curve.png', curve, _threshold(run_dir), progress=progress)
    if phases:
        task = _run_task(run_dir)
        columns = list(phases[0])[3:]
        background, marks = None, []
        if 'row' in columns and 'col' in columns:
            xcol, ycol, cells = 'col', 'row', True
            if task is not None and hasattr(task, 'grid'):
                background = ('maze', task.grid)
                marks = [('task start', task.start[1], task.start[0]), ('goal', task.exit[1], task.exit[0])]
        else:
            xy = [c for c in columns if c.endswith('.x') and not c.endswith('.vx')]
            xcol, ycol, cells = (xy[0], xy[0][:-2] + '.y', False) if xy else (columns[0], columns[-1], False)
        points = [(int(r['phase_index']), float(r[xcol]), float(r[ycol])) for r in phases]
        if background is None and task is not None and hasattr(task, 'model') and not cells:
            xs, ys = [p[1] for p in points], [p[2] for p in points]
            pad = max(0.1, 0.15 * max(max(xs) - min(xs), max(ys) - min(ys)))
            cx, cy = (max(xs) + min(xs)) / 2, (max(ys) + min(ys)) / 2
            half = max(max(xs) - min(xs), max(ys) - min(ys)) / 2 + pad
            extent = (cx - half, cx + half, cy - half, cy + half)
            try:
                task.reset(seed=0)
                background = ('image', top_view(task, extent), extent)
            except Exception:  # noqa: B902 (no GL here: plain axes)
                background = None
        written += phase_scatter(points, xcol, ycol, run_dir / 'phase_scatter.png', background, marks, cells)
    return written
