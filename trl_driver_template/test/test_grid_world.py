"""The template robot's core (no ROS): moves, the episode's end, and set_state's refusals leaving it unmoved."""
import math

import pytest

from trl_driver_template.grid_world import BASE, GOAL, VIEW, WALL, GridRobot


def test_moves_walls_the_goal_and_truncation():
    robot = GridRobot(max_steps=30)
    view = robot.reset()
    assert view.shape == (VIEW, VIEW) and view[VIEW // 2, VIEW // 2] == BASE and robot.cell == (0, 0)
    _, reward, terminated, truncated = robot.step(2)  # east: free
    assert robot.cell == (0, 1) and reward == 0.0 and not terminated and not truncated
    robot.step(0)  # north: off the grid, the base stays
    assert robot.cell == (0, 1) and robot.elapsed == 2
    robot.set_state(['base_x', 'base_y'], [4.0, 6.0], ['elapsed'], [3.0])
    obs, reward, terminated, truncated = robot.step(1)  # south onto the goal
    assert robot.cell == (5, 6) and reward == 1.0 and terminated and not truncated
    robot.set_state(['base_y', 'base_x'], [0.0, 0.0], ['elapsed'], [29.0])
    *_, terminated, truncated = robot.step(1)
    assert truncated and not terminated
    assert robot.observe()[VIEW // 2, VIEW // 2 + 3] == WALL  # (1, 3) is a wall, 3 cells east of (1, 0)
    robot.set_state(['base_x', 'base_y'], [4.0, 6.0], [], [])
    assert robot.observe()[VIEW // 2 + 1, VIEW // 2] == GOAL and robot.elapsed == 0


@pytest.mark.parametrize('joints,positions,extras,values,message', [
    (['base_x'], [0.0, 1.0], [], [], '1 joint names for 2 positions'),
    (['base_x', 'wheel'], [0.0, 1.0], [], [], "this robot has exactly \\['base_x', 'base_y'\\]"),
    (['base_x', 'base_y'], [0.0, 0.0], ['battery'], [1.0], "extras \\['battery'\\]: unknown"),
    (['base_x', 'base_y'], [math.nan, 0.0], [], [], 'finite integers'),
    (['base_x', 'base_y'], [0.5, 0.0], [], [], 'finite integers'),
    (['base_x', 'base_y'], [1.0, 1.0], [], [], 'is a wall'),
    (['base_x', 'base_y'], [9.0, 0.0], [], [], 'off the 6 x 7 grid'),
    (['base_x', 'base_y'], [0.0, 0.0], ['elapsed'], [61.0], 'outside \\[0, 60\\]'),
])
def test_set_state_refuses_and_nothing_moves(joints, positions, extras, values, message):
    robot = GridRobot()
    robot.set_state(['base_x', 'base_y'], [2.0, 2.0], ['elapsed'], [4.0])
    with pytest.raises(ValueError, match=message):
        robot.set_state(joints, positions, extras, values)
    assert robot.get_state() == (['base_x', 'base_y'], [2.0, 2.0], ['elapsed'], [4.0])
    with pytest.raises(ValueError, match='action 4 out of range'):
        robot.step(4)
    assert robot.cell == (2, 2) and robot.elapsed == 4


def test_bad_layouts_are_refused():
    with pytest.raises(ValueError, match="one 'S'"):
        GridRobot(['..G'])
    with pytest.raises(ValueError, match='equal rows'):
        GridRobot(['S.', 'G..'])
