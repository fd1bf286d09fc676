"""`trl heatmap RUN` through the real nodes (a sim node of the run's task, a tendency node on its tendency.pt): a
classifier trained here to a known answer (the right half of maze7 succeeds) comes back as the heat map, cell by
cell; bad input is refused naming it (no tendency.pt, a grid on a maze, a joint range's bound)."""
import csv
import subprocess

import numpy as np
import pytest

from helpers.train_run import TRL
from trl_tools import train

pytestmark = pytest.mark.ros


def _run_with_classifier(tmp_path):
    """A maze7 run folder (dry run) and a tendency.pt that says: the right half (col > 3) succeeds."""
    from trl_learning.checkpoint import atomic_torch_save
    from trl_learning.tendency import TendencyClassifier
    from trl_learning.tendency_inputs import ClassifierInputs
    from trl_tools import launch_plan
    assert train.train('maze7', runs_root=str(tmp_path / 'runs'), dry_run=True) == 0
    [run] = list((tmp_path / 'runs').iterdir())
    task = train._make_task(launch_plan.read_run_config(run))
    inputs = ClassifierInputs((9, 9), 'mono8', 'maze_codes', 10000)
    classifier = TendencyClassifier(inputs.net_shape, epochs=100, seed=0)
    for r, c in np.argwhere(task.grid == 0):
        obs = task.set_state(task.cell_state(int(r), int(c)))
        classifier.add_episode(inputs.batch([('mono8', lambda o=obs: o)]), bool(c > 3))
    assert classifier.update().accuracy == 1.0
    atomic_torch_save(dict(classifier.state_dict(), trained_phase=1), run / 'tendency.pt')
    return run, task


@pytest.mark.timeout(240)
def test_the_heat_map_shows_the_classifiers_answer_cell_by_cell(tmp_path):
    run, task = _run_with_classifier(tmp_path)
    out = subprocess.run([TRL, 'heatmap', str(run)], capture_output=True, text=True, timeout=180)
    assert out.returncode == 0, out.stdout + out.stderr
    with open(run / 'heatmap.csv', newline='') as f:
        rows = list(csv.DictReader(f))
    free = {(int(c), int(r)) for r, c in np.argwhere(task.grid == 0)}
    assert {(int(float(r['x'])), int(float(r['y']))) for r in rows} == free  # every free cell, once
    right = [float(r['hint']) for r in rows if float(r['x']) > 3]
    left = [float(r['hint']) for r in rows if float(r['x']) <= 3]
    assert min(right) > 0.5 and max(left) < -0.5, (right, left)  # the classifier's answer, through the nodes
    for ext in ('png', 'svg'):
        assert (run / f'heatmap.{ext}').stat().st_size > 1000
    assert {'heatmap_sim.log', 'heatmap_tendency.log'} <= {p.name for p in (run / 'logs').iterdir()}


def test_bad_input_is_refused_naming_it(tmp_path):
    assert train.train('maze7', runs_root=str(tmp_path / 'runs'), dry_run=True) == 0
    [run] = list((tmp_path / 'runs').iterdir())
    out = subprocess.run([TRL, 'heatmap', str(run)], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and 'tendency.pt: missing; only variant trl trains' in out.stderr
    (run / 'tendency.pt').write_bytes(b'')
    out = subprocess.run([TRL, 'heatmap', str(run), '--grid', 'row=0:6:7'], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 2 and "a maze's heat map is every free cell" in out.stderr
    out = subprocess.run([TRL, 'heatmap', str(run), '--at', 'start'], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and '--at: picks the screen of a Mario heat map; maze7 has none' in out.stderr
    out = subprocess.run([TRL, 'heatmap', str(tmp_path / 'nothing')], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and 'no such run folder' in out.stderr


def test_grids_outside_a_tasks_limits_are_refused_naming_the_bound():
    from trl_sim.tasks import make_task
    from trl_tools import heatmap
    task = make_task('conveyance')
    task.reset(seed=0)
    template, ranges = task.get_state(), heatmap.joint_ranges(task.model)
    with pytest.raises(ValueError, match=r"--grid crane_x=-0.9:0.5: below the joint's lower bound -0.7"):
        heatmap.conveyance_panels(template, ranges, axes=[heatmap.parse_axis('crane_x=-0.9:0.5:5'),
                                                          heatmap.parse_axis('crane_y=-0.5:0.5:5')])
    with pytest.raises(ValueError, match=r"crane_z=0.5:0.5: above the joint's upper bound 0.3"):
        heatmap.conveyance_panels(template, ranges, height=0.5)
    with pytest.raises(ValueError, match='not a joint or extra of the task'):
        heatmap.check_axes([heatmap.parse_axis('elbow=0:1:3')], template, ranges)
    with pytest.raises(ValueError, match='NAME=LO:HI:N'):
        heatmap.parse_axis('crane_x=-0.5:0.5')
    open_, closed = heatmap.conveyance_panels(template, ranges, n=4)
    assert len(open_.states) == 16 and open_.title.startswith('gripper open')
    state = dict(zip(closed.states[5].joint_names, closed.states[5].joint_positions))
    extras = dict(zip(closed.states[5].extra_names, closed.states[5].extra_values))
    assert state['finger_0_joint'] == 0.06 and extras['grip'] == 1.0 and extras['target_x'] == state['crane_x']
    task.set_state(closed.states[5])  # a state the task takes (at rest, in range)


@pytest.mark.timeout(240)
def test_the_mario_heat_map_places_him_on_every_open_tile_of_the_chosen_screen(tmp_path):
    """Fig. 5 for Mario: a classifier trained here to say 'the right half of the screen succeeds' comes back
    tile by tile over the screen of the first keyframe, at Mario.placements (no solid tile touched); bad choices
    are refused."""
    import dataclasses
    from trl_learning.checkpoint import atomic_torch_save
    from trl_learning.tendency import TendencyClassifier
    from trl_learning.tendency_inputs import ClassifierInputs
    from trl_tools import launch_plan
    assert train.train('mario', runs_root=str(tmp_path / 'runs'), dry_run=True) == 0
    [run] = list((tmp_path / 'runs').iterdir())
    task = train._make_task(launch_plan.read_run_config(run))
    key = task.shipped_states()['1/5 of the level']
    task.set_state(key)
    places = task.placements()
    first = places[0][2] - places[0][1]
    inputs = ClassifierInputs((13, 16), 'mono8', 'maze_codes', 10000)
    classifier = TendencyClassifier(inputs.net_shape, epochs=100, seed=0)
    for _, k, x, y in places:
        obs = task.set_state(dataclasses.replace(key, extra_values=[x, y, 0.0]))
        classifier.add_episode(inputs.batch([('mono8', lambda o=obs: o)]), bool(k > 7))
    assert classifier.update().accuracy == 1.0
    atomic_torch_save(dict(classifier.state_dict(), trained_phase=1), run / 'tendency.pt')
    out = subprocess.run([TRL, 'heatmap', str(run), '--at', '1/5 of the level'], capture_output=True, text=True,
                         timeout=180)
    assert out.returncode == 0, out.stdout + out.stderr
    with open(run / 'heatmap.csv', newline='') as f:
        rows = list(csv.DictReader(f))
    assert {(float(r['x']), float(r['y'])) for r in rows} == {(x, y) for _, _, x, y in places}
    right = [float(r['hint']) for r in rows if float(r['x']) > first + 7]
    rest = [float(r['hint']) for r in rows if float(r['x']) <= first + 7]
    assert min(right) > 0.5 and max(rest) < -0.5
    for args, needle in ((['--at', 'castle'], "--at 'castle': one of the shipped states ['start', 'goal'"),
                         (['--grid', 'x=0:5:6'], 'a Mario heat map is every open tile of one screen')):
        bad = subprocess.run([TRL, 'heatmap', str(run), *args], capture_output=True, text=True, timeout=60)
        assert bad.returncode == 2 and needle in bad.stderr, bad.stderr
