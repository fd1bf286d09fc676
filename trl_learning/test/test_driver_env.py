"""The curriculum environment over driver calls: walks, nearby sets, counters, and the whole loop on a maze."""
import numpy as np
import pytest

from trl_learning.driver_env import DriverCurriculumEnv, TaskDriver
from trl_sim.goals import goal_state
from trl_sim.maze import FREE, Maze


def _env(**kw):
    maze = Maze(7, max_steps=100, layout_seed=3)
    return DriverCurriculumEnv(TaskDriver(maze), goal_state(maze), **kw), maze


def test_walks_move_by_at_most_their_length_and_start_fresh_episodes():
    env, maze = _env()
    rng = np.random.default_rng(0)
    goal = env.goal_state()
    for steps in (1, 3, 6):
        s = env.random_walk(goal, steps, rng)
        row, col, counter = s.extra_values
        assert abs(row - goal.extra_values[0]) + abs(col - goal.extra_values[1]) <= steps
        assert counter == 0  # the 'steps' counter of the walk is not carried into the start state
    assert len(env.state_vector(goal)) == 2  # row, col: the counter is not compared by the kernel


def test_task_start_and_goal():
    env, maze = _env()
    assert env.task_start_states()[0].extra_values[:2] == [0.0, 3.0]
    assert env.goal_state().extra_values[:2] == [6.0, 3.0]


def test_a_goal_the_driver_refuses_is_an_error_at_once():
    maze = Maze(7, layout_seed=3)
    with pytest.raises(ValueError, match='is a wall'):
        DriverCurriculumEnv(TaskDriver(maze), maze.cell_state(1, 1))
    from trl_common.task_types import TaskState
    with pytest.raises(ValueError, match="unknown extra"):
        DriverCurriculumEnv(TaskDriver(maze), TaskState(extra_names=['x'], extra_values=[1.0]))


def test_an_episode_counter_the_driver_states_lack_is_refused_naming_it():
    maze = Maze(7, layout_seed=3)
    with pytest.raises(ValueError, match=r"episode_counters \['elapsed'\]: not among the extras of the driver's "
                                         r"states \['row', 'col', 'steps'\]"):
        DriverCurriculumEnv(TaskDriver(maze), goal_state(maze), episode_counters=['elapsed'])
    assert DriverCurriculumEnv(TaskDriver(maze), goal_state(maze), episode_counters=[]).counters == ()


def test_sample_nearby_makes_count_short_walks():
    env, _ = _env(nearby_steps=2)
    near = env.sample_nearby(env.goal_state(), 10, np.random.default_rng(1))
    goal = env.goal_state().extra_values
    assert len(near) == 10
    assert all(abs(s.extra_values[0] - goal[0]) + abs(s.extra_values[1] - goal[1]) <= 2 for s in near)


def test_vector_names_match_the_vector():
    from trl_sim.tasks import make_task
    for name in ('maze7', 'grasp'):
        task = make_task(name)
        env = DriverCurriculumEnv(TaskDriver(task), task.get_state())
        state = env.task_start_states()[0]
        assert len(env.vector_names(state)) == len(env.state_vector(state))
    maze_env, _ = _env()
    assert maze_env.vector_names(maze_env.goal_state()) == ['row', 'col']


def test_progress_towards_the_task_start():
    pytest.importorskip('rclpy')
    from trl_learning.curriculum_files import progress_towards_start
    env, maze = _env()
    assert progress_towards_start(env, [env.goal_state()]) == 0.0
    assert progress_towards_start(env, env.task_start_states()) == 1.0
    halfway = maze.cell_state(3, 3)
    assert progress_towards_start(env, [env.goal_state(), halfway]) == pytest.approx(0.5)


class _EndingDriver(TaskDriver):
    """TaskDriver that remembers whether the walk since the last set_state stepped into a terminal state."""

    ended = False

    def set_state(self, state) -> None:
        self.ended = False
        super().set_state(state)

    def step(self, action: int) -> bool:
        done = super().step(action)
        self.ended |= done
        return done


def test_a_walk_that_steps_onto_the_exit_returns_the_cell_before_it():
    maze = Maze(7, max_steps=100, layout_seed=3)
    driver = _EndingDriver(maze)
    env = DriverCurriculumEnv(driver, goal_state(maze))
    exit_row, exit_col = (int(v) for v in env.goal_state().extra_values[:2])
    beside = [(exit_row + dr, exit_col + dc) for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1))]
    beside = [(r, c) for r, c in beside if 0 <= r < 7 and 0 <= c < 7 and maze.grid[r, c] == FREE]
    rng = np.random.default_rng(4)
    ended = 0
    for _ in range(200):
        s = env.random_walk(maze.cell_state(*beside[0]), 6, rng)
        cell = (int(s.extra_values[0]), int(s.extra_values[1]))
        assert cell != (exit_row, exit_col)  # never the exit: a terminal state is no start state
        assert s.extra_values[2] == 0        # a fresh start, also when the walk ended early
        if driver.ended:                     # the state before the step onto the exit: a cell beside it
            ended += 1
            assert cell in beside
    assert ended > 20  # many walks from beside the exit step onto it


def _corridor_maze():
    """A 7 x 7 maze whose only free cells are column 3: the task start (0, 3) above, the exit (6, 3) below."""
    from trl_sim.maze import WALL
    grid = np.full((7, 7), WALL, dtype=np.uint8)
    grid[:, 3] = FREE
    return Maze(7, max_steps=100, layout=grid)


def test_a_self_avoiding_walk_goes_on_along_a_corridor_where_a_uniform_one_wanders():
    # From (5, 3), beside the exit: the one action that reaches an unvisited cell is 'up' at every step (down is
    # the exit, undone; left and right are walls, the same cell, visited), so 4 steps end at (1, 3), every time.
    # The rule compares cells, not the 'steps' counter: a bump into a wall must not count as a new state.
    maze = _corridor_maze()
    walks = {}
    for rule in ('uniform', 'self_avoiding'):
        env = DriverCurriculumEnv(TaskDriver(maze), maze.cell_state(*maze.exit), walk_rule=rule)
        rng = np.random.default_rng(0)
        ends = [env.random_walk(maze.cell_state(5, 3), 4, rng) for _ in range(50)]
        assert all(s.extra_values[2] == 0 for s in ends)  # fresh starts
        walks[rule] = [(int(s.extra_values[0]), int(s.extra_values[1])) for s in ends]
    assert set(walks['self_avoiding']) == {(1, 3)}
    # a uniform walk climbs 4 cells in 4 steps only if every action is 'up' (1 in 256)
    assert len(set(walks['uniform'])) > 1 and walks['uniform'].count((1, 3)) < 10


def test_a_self_avoiding_walk_at_a_dead_end_steps_back_and_never_onto_the_exit():
    # From (5, 3) the dead end (0, 3) is 5 steps up. There every action revisits: 'up', 'left', 'right' bump
    # (stay), 'down' steps back to (1, 3); one of them is taken uniformly, so 6-step walks end at (0, 3) or
    # (1, 3), and long walks wander back down the corridor, but never onto the exit.
    maze = _corridor_maze()
    env = DriverCurriculumEnv(TaskDriver(maze), maze.cell_state(*maze.exit), walk_rule='self_avoiding')
    rng = np.random.default_rng(1)
    ends = {}
    for steps in (5, 6, 30):
        cells = [env.random_walk(maze.cell_state(5, 3), steps, rng) for _ in range(60)]
        ends[steps] = [(int(s.extra_values[0]), int(s.extra_values[1])) for s in cells]
        assert maze.exit not in ends[steps]
    assert set(ends[5]) == {(0, 3)}
    assert set(ends[6]) == {(0, 3), (1, 3)}  # stayed (3 in 4) or stepped back (1 in 4): both happen in 60
    assert max(row for row, _ in ends[30]) >= 2  # back down the corridor


def test_a_self_avoiding_walk_longer_than_the_step_limit_undoes_into_states_the_driver_takes():
    # The walk's undo sets the state before the try with its counters at 0: the maze refuses steps > max_steps
    from trl_sim.maze import WALL
    grid = np.full((7, 7), WALL, dtype=np.uint8)
    grid[:, 3] = FREE
    maze = Maze(7, max_steps=3, layout=grid)
    env = DriverCurriculumEnv(TaskDriver(maze), maze.cell_state(*maze.exit), walk_rule='self_avoiding')
    s = env.random_walk(maze.cell_state(5, 3), 6, np.random.default_rng(0))
    assert s.extra_values[2] == 0 and int(s.extra_values[0]) in (0, 1)


def test_visited_is_compared_on_the_state_vector_rounded_and_without_the_sign_of_zero():
    from trl_common.task_types import TaskState
    env, _ = _env(walk_rule='self_avoiding')

    def cell(row, col):
        return TaskState(extra_names=['row', 'col', 'steps'], extra_values=[row, col, 7.0])
    assert env._visit_key(cell(0.0, 3.0)) == env._visit_key(cell(-0.0, 3.0))
    assert env._visit_key(cell(0.1 + 0.2, 3.0)) == env._visit_key(cell(0.3, 3.0))
    assert env._visit_key(cell(1.0, 3.0)) != env._visit_key(cell(1.001, 3.0))


class _AlwaysEnding:
    """A StateDriver whose every action ends the episode (a robot on the edge of a fall, say)."""

    num_actions = 3

    def __init__(self, maze):
        self.maze, self.steps = maze, 0

    def reset(self):
        self.maze.reset()
        return self.maze.get_state()

    def set_state(self, state):
        self.maze.set_state(state)

    def step(self, action):
        self.steps += 1
        return True

    def get_state(self):
        return self.maze.get_state()


def test_a_self_avoiding_walk_where_every_action_ends_the_episode_stays_where_it_began():
    maze = _corridor_maze()
    driver = _AlwaysEnding(maze)
    env = DriverCurriculumEnv(driver, maze.cell_state(*maze.exit), walk_rule='self_avoiding')
    s = env.random_walk(maze.cell_state(2, 3), 5, np.random.default_rng(0))
    assert s.extra_values == [2.0, 3.0, 0.0]
    assert driver.steps == 3  # each action tried once, then the walk stopped


def test_an_unknown_walk_rule_is_refused_naming_the_rules():
    maze = _corridor_maze()
    with pytest.raises(ValueError, match="walk_rule = 'levy': one of uniform, self_avoiding"):
        DriverCurriculumEnv(TaskDriver(maze), maze.cell_state(*maze.exit), walk_rule='levy')


def test_the_curriculum_builds_its_environment_with_the_configured_walk_rule(tmp_path):
    from trl_learning.curriculum_config import CurriculumNodeConfig
    from trl_learning.curriculum_run import open_env
    goal = tmp_path / 'goal.yaml'
    goal.write_text('- name: exit\n  extras: {row: 6, col: 3}\n')
    maze = _corridor_maze()
    for rule in ('uniform', 'self_avoiding'):
        config = CurriculumNodeConfig(goal_file=str(goal), walk_rule=rule).validate()
        _, env, _ = open_env(TaskDriver(maze), config)
        assert env.walk_rule == rule
