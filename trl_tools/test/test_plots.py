"""The run folder's figures (trl_tools.plots, matplotlib), from hand-made run files: both figures in PNG and SVG,
the learning curve with the task-start curve and the phases, the maze scatter over the maze's walls, a MuJoCo
task's top view the right way round."""
import csv

import cv2
import numpy as np

from trl_tools import plots, train


def _write(path, fields, rows):
    with open(path, 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(fields)
        w.writerows(rows)


def test_a_maze_runs_figures_show_the_walls_the_curve_and_the_phases(tmp_path):
    assert train.train('maze7', runs_root=str(tmp_path / 'runs'), dry_run=True) == 0
    [run] = list((tmp_path / 'runs').iterdir())
    rows = [[1000.0 + i, 20 * (i + 1), i % 2, 1 + i // 40, i, int(i % 3 == 0), 20, 1, 0, 0] for i in range(120)]
    _write(run / 'metrics.csv', ['wall_time', 'env_steps', 'worker', 'phase_index', 'start_id', 'success', 'steps',
                                 'task_return', 'tendency_return', 'hinted_steps'], rows)
    _write(run / 'task_start_eval.csv',
           ['wall_time', 'env_steps', 'episodes', 'successes', 'success_rate', 'mean_steps'],
           [[1000.0, 1000, 10, 1, 0.1, 90], [1001.0, 2000, 10, 9, 0.9, 20]])
    task = plots._run_task(run)
    free = np.argwhere(task.grid == 0)
    _write(run / 'phase_states.csv', ['phase_index', 'source', 'slot', 'row', 'col'],
           [[1 + i % 3, 'goal', i, int(r), int(c)] for i, (r, c) in enumerate(free[:30])])
    written = plots.write_run_plots(run)
    assert sorted(p.name for p in written) == ['learning_curve.png', 'learning_curve.svg', 'phase_scatter.png',
                                               'phase_scatter.svg']
    curve = (run / 'learning_curve.svg').read_text()
    assert 'task start: success of the evaluations' in curve and 'mastery threshold (80%)' in curve
    scatter = cv2.imread(str(run / 'phase_scatter.png'))
    grey = np.all(np.abs(scatter.astype(int) - scatter[..., :1].astype(int)) < 3, axis=-1) & (scatter[..., 0] < 200) \
        & (scatter[..., 0] > 60)
    assert grey.mean() > 0.05, 'no walls drawn under the scatter'  # the maze's walls, in grey
    assert 'task start' in (run / 'phase_scatter.svg').read_text()


def test_the_top_view_has_x_to_the_right_and_y_up():
    from trl_sim.tasks import make_task
    task = make_task('pick_and_place')
    task.reset(seed=0)
    extent = (-1.0, 1.0, -1.0, 1.0)
    img = plots.top_view(task, extent, size=200).astype(int)
    corner = img[2, 2]  # (-1, 1): empty floor
    for x, y, _ in [p[:3] for p in task.get_state().object_poses]:  # the plates, drawn where their x, y say
        col, row = int((x + 1) / 2 * 199), int((1 - y) / 2 * 199)
        assert np.abs(img[row, col] - corner).sum() > 60, (x, y, img[row, col], corner)
        mirrored = img[int((1 + y) / 2 * 199), col]  # y flipped: floor there (the plates are not mirrored)
        assert np.abs(mirrored - corner).sum() < 60 or abs(y) < 0.1
