"""The run folder's figures, drawn with OpenCV (already a dependency; no plotting library added for two PNGs).

learning_curve.png: success rate of the last 50 episodes (all start states, the curriculum's and the task's)
against env steps, with a dotted line where each phase began.
phase_scatter.png: the start states of every phase, coloured from early (blue) to late (red), as the paper's
Fig. 5 and Fig. 10 show them; mazes plot (col, row) with row 0 at the top, other tasks their first object's x, y.
"""
import csv
import pathlib
from typing import List, Optional, Sequence, Tuple

import cv2
import numpy as np

from trl_learning.training_stats import read_metrics

W, H, MARGIN = 800, 500, 70
BLACK, GREY, WHITE = (0, 0, 0), (190, 190, 190), (255, 255, 255)


def _canvas() -> np.ndarray:
    return np.full((H, W, 3), 255, np.uint8)


def _text(img, text, org, scale=0.5, color=BLACK):
    cv2.putText(img, text, org, cv2.FONT_HERSHEY_SIMPLEX, scale, color, 1, cv2.LINE_AA)


def _tick(value: float, lim) -> str:
    span = abs(lim[1] - lim[0])
    return f'{value:,.0f}' if span >= 50 else f'{value:.1f}' if span >= 2 else f'{value:.2f}'


def _axes(img, xlim, ylim, xlabel, ylabel, title, flip_y=False):
    x0, y0, x1, y1 = MARGIN, H - MARGIN, W - 30, 40
    cv2.rectangle(img, (x0, y1), (x1, y0), BLACK, 1)
    for i in range(6):
        fx = xlim[0] + (xlim[1] - xlim[0]) * i / 5
        px = int(x0 + (x1 - x0) * i / 5)
        cv2.line(img, (px, y0), (px, y0 + 5), BLACK, 1)
        _text(img, _tick(fx, xlim), (px - 20, y0 + 22), 0.4)
        fy = ylim[0] + (ylim[1] - ylim[0]) * i / 5
        py = int(y0 - (y0 - y1) * i / 5) if not flip_y else int(y1 + (y0 - y1) * i / 5)
        cv2.line(img, (x0 - 5, py), (x0, py), BLACK, 1)
        _text(img, _tick(fy, ylim), (x0 - 55, py + 4), 0.4)
    _text(img, xlabel, ((x0 + x1) // 2 - 40, H - 20))
    _text(img, ylabel, (5, 25))
    (tw, _), _ = cv2.getTextSize(title, cv2.FONT_HERSHEY_SIMPLEX, 0.55, 1)
    _text(img, title, (x1 - tw, 25), 0.55)  # right-aligned: the y label sits top left

    def to_px(x, y):
        px = x0 + (x - xlim[0]) / ((xlim[1] - xlim[0]) or 1) * (x1 - x0)
        fy = (y - ylim[0]) / ((ylim[1] - ylim[0]) or 1)
        py = y1 + fy * (y0 - y1) if flip_y else y0 - fy * (y0 - y1)
        return int(round(px)), int(round(py))
    return to_px


def learning_curve(metrics: Sequence[dict], phase_steps: Sequence[float], path, window: int = 50) -> pathlib.Path:
    img = _canvas()
    steps = np.array([r['env_steps'] for r in metrics], float)
    success = np.array([r['success'] for r in metrics], float)
    xmax = float(steps.max()) if len(steps) else 1.0
    to_px = _axes(img, (0, xmax), (0, 1), 'env steps', 'success rate', f'success of the last {window} episodes')
    for s in phase_steps:
        px, _ = to_px(s, 0)
        for y in range(40, H - MARGIN, 8):
            cv2.line(img, (px, y), (px, y + 3), GREY, 1)
    if len(steps):
        csum = np.cumsum(np.insert(success, 0, 0))
        n = np.arange(1, len(success) + 1)
        lo = np.maximum(0, n - window)
        rate = (csum[n] - csum[lo]) / (n - lo)
        pts = np.array([to_px(x, y) for x, y in zip(steps, rate)], np.int32)
        cv2.polylines(img, [pts], False, (200, 80, 0), 2, cv2.LINE_AA)
    cv2.imwrite(str(path), img)
    return pathlib.Path(path)


def _colour(i: int, n: int) -> Tuple[int, int, int]:
    t = i / max(1, n - 1)
    return int(255 * (1 - t)), 60, int(255 * t)  # BGR: blue -> red


def phase_scatter(points: Sequence[Tuple[int, float, float]], xlabel: str, ylabel: str, path,
                  flip_y: bool = False, marks: Optional[List[Tuple[str, float, float]]] = None) -> pathlib.Path:
    img = _canvas()
    xs = [p[1] for p in points] + [m[1] for m in marks or []]
    ys = [p[2] for p in points] + [m[2] for m in marks or []]
    pad_x = (max(xs) - min(xs)) * 0.05 or 1.0
    pad_y = (max(ys) - min(ys)) * 0.05 or 1.0
    to_px = _axes(img, (min(xs) - pad_x, max(xs) + pad_x), (min(ys) - pad_y, max(ys) + pad_y), xlabel, ylabel,
                  'start states by phase (blue: first, red: last)', flip_y)
    phases = sorted({p[0] for p in points})
    rank = {ph: i for i, ph in enumerate(phases)}
    rng = np.random.default_rng(0)
    for ph, x, y in points:
        jitter = rng.uniform(-0.15, 0.15, 2) * (pad_x, pad_y) if flip_y else (0, 0)
        cv2.circle(img, to_px(x + jitter[0], y + jitter[1]), 4, _colour(rank[ph], len(phases)), -1, cv2.LINE_AA)
    for label, x, y in marks or []:
        px, py = to_px(x, y)
        cv2.drawMarker(img, (px, py), BLACK, cv2.MARKER_STAR, 14, 2)
        _text(img, label, (px + 8, py - 8))
    cv2.imwrite(str(path), img)
    return pathlib.Path(path)


def _read_csv(path) -> List[dict]:
    with open(path, newline='') as f:
        return list(csv.DictReader(f))


def write_run_plots(run_dir) -> List[pathlib.Path]:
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
        written.append(learning_curve(metrics, [v for k, v in sorted(first.items()) if k > 1],
                                      run_dir / 'learning_curve.png'))
    if phases:
        columns = list(phases[0])[3:]
        if 'row' in columns and 'col' in columns:
            xcol, ycol, flip = 'col', 'row', True
        else:
            xy = [c for c in columns if c.endswith('.x') and not c.endswith('.vx')]
            xcol, ycol, flip = (xy[0], xy[0][:-2] + '.y', False) if xy else (columns[0], columns[-1], False)
        points = [(int(r['phase_index']), float(r[xcol]), float(r[ycol])) for r in phases]
        written.append(phase_scatter(points, xcol, ycol, run_dir / 'phase_scatter.png', flip))
    return written
