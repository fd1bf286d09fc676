"""The Maze (paper App. C.1): layout, dynamics, observation, reset-to-state, bad input."""
import math

import numpy as np
import pytest

from trl_sim.maze import (AGENT, EXIT, FREE, MOVES, OUTSIDE, WALL, MODELS, Maze, generate_layout, load_layout, solve)
from trl_sim.task_api import TaskState


def _reachable(grid, start):
    n, seen, todo = grid.shape[0], {start}, [start]
    while todo:
        r, c = todo.pop()
        for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            nxt = (r + dr, c + dc)
            if 0 <= nxt[0] < n and 0 <= nxt[1] < n and grid[nxt] == FREE and nxt not in seen:
                seen.add(nxt)
                todo.append(nxt)
    return seen


@pytest.mark.parametrize('n,seed', [(3, 0), (7, 1), (8, 2), (40, 40), (41, 3), (100, 100)])
def test_every_free_cell_is_reachable_and_start_and_exit_are_open(n, seed):
    grid = generate_layout(n, seed)
    assert grid[0, n // 2] == FREE and grid[n - 1, n // 2] == FREE
    free = {tuple(x) for x in np.argwhere(grid == FREE)}
    assert _reachable(grid, (0, n // 2)) == free


@pytest.mark.parametrize('n', [40, 100])
def test_shipped_layouts_are_the_documented_generator_output(n):
    assert np.array_equal(load_layout(MODELS / f'maze{n}.txt'), generate_layout(n, n))
    assert Maze(n).name == f'maze{n}'


def test_scripted_solver_reaches_the_exit_with_reward_one():
    for n in (7, 40, 100):
        maze = Maze(n, max_steps=100_000)
        maze.reset()
        actions = solve(maze)
        results = [maze.step(a) for a in actions]
        assert results[-1].terminated and results[-1].reward_terms == {'task': 1.0}
        assert not any(r.terminated or r.truncated for r in results[:-1])
        assert all(r.reward == 0.0 for r in results[:-1])


def test_blocked_moves_leave_the_agent_in_place():
    maze = Maze(7)
    maze.reset()
    before = maze.get_state().extra_values[:2]
    maze.step(0)  # north from row 0: off the grid
    assert maze.get_state().extra_values[:2] == before


def test_truncation_at_max_steps_is_not_termination():
    maze = Maze(7, max_steps=3)
    maze.reset()
    steps = [maze.step(0) for _ in range(3)]
    assert [s.truncated for s in steps] == [False, False, True]
    assert not any(s.terminated for s in steps)


def test_observation_is_the_9x9_egocentric_view():
    maze = Maze(7)
    obs = maze.reset()
    assert obs.shape == (9, 9) and obs.dtype == np.uint8
    assert obs[4, 4] == AGENT
    assert (obs[:4] == OUTSIDE).all()          # the agent is on row 0: everything north is outside
    maze.set_state(maze.cell_state(6, 2))
    assert maze.observe()[4, 5] == EXIT        # the exit [6, 3] is east of [6, 2]
    assert set(np.unique(maze.observe())) <= {FREE, WALL, EXIT, AGENT, OUTSIDE}


def test_get_then_set_state_reproduces_the_observation_bit_for_bit():
    maze = Maze(40)
    maze.reset()
    rng = np.random.default_rng(0)
    for _ in range(50):
        maze.step(int(rng.integers(4)))
    state, obs = maze.get_state(), maze.observe()
    other = Maze(40)
    other.reset()
    assert np.array_equal(other.set_state(state), obs)
    assert other.get_state() == state


def test_same_seed_same_trajectory():
    def run(seed):
        maze, rng = Maze(40), np.random.default_rng(seed)
        maze.reset(seed=seed)
        return [maze.step(int(rng.integers(4))).observation.tobytes() for _ in range(100)]
    assert run(5) == run(5)


@pytest.mark.parametrize('state,needle', [
    (TaskState(extra_names=['row', 'col'], extra_values=[0.0]), '2 extra names but 1 values'),
    (TaskState(extra_names=['row', 'col'], extra_values=[math.nan, 3.0]), 'not a finite number'),
    (TaskState(extra_names=['row', 'col'], extra_values=[0.0, math.inf]), 'not a finite number'),
    (TaskState(extra_names=['row', 'colum'], extra_values=[0.0, 3.0]), "unknown extra ['colum']"),
    (TaskState(extra_names=['row', 'col'], extra_values=[0.5, 3.0]), 'row = 0.5 is not an integer'),
    (TaskState(extra_names=['row', 'col'], extra_values=[9.0, 3.0]), 'outside the 7 x 7 maze'),
    (TaskState(extra_names=['row', 'col'], extra_values=[1.0, 1.0]), 'is a wall'),
    (TaskState(joint_names=['elbow'], joint_positions=[0.1]), 'no joints or objects'),
    (TaskState(extra_names=['row'], extra_values=[0.0]), "needs extras 'row' and 'col'"),
])
def test_bad_states_are_refused_and_change_nothing(state, needle):
    maze = Maze(7)
    maze.reset()
    maze.step(2)
    before, obs = maze.get_state(), maze.observe()
    with pytest.raises(ValueError) as err:
        maze.set_state(state)
    assert needle in str(err.value)
    assert maze.get_state() == before and np.array_equal(maze.observe(), obs)


@pytest.mark.parametrize('action', [-1, 4, 1.5, True, 'N'])
def test_bad_actions_are_refused(action):
    maze = Maze(7)
    maze.reset()
    with pytest.raises(ValueError, match='action'):
        maze.step(action)


def test_bad_layout_files_name_the_problem(tmp_path):
    bad = tmp_path / 'bad.txt'
    bad.write_text('...\n.x.\n...\n')
    with pytest.raises(ValueError, match="unknown characters"):
        load_layout(bad)
    bad.write_text('.#.\n...\n')
    with pytest.raises(ValueError, match='n x n grid'):
        load_layout(bad)
    bad.write_text('...\n...\n.#.\n')
    with pytest.raises(ValueError, match='exit cell'):
        load_layout(bad)


def test_random_walk_helper_returns_a_reachable_state():
    maze = Maze(7)
    rng = np.random.default_rng(0)
    free = {tuple(x) for x in np.argwhere(maze.grid == FREE)}
    for _ in range(50):
        s = maze.random_walk(maze.cell_state(0, 3), 10, rng)
        assert (int(s.extra_values[0]), int(s.extra_values[1])) in free


def test_random_walk_helper_never_returns_the_exit():
    maze = Maze(7)
    exit_cell = tuple(int(v) for v in maze.exit)
    beside = next((exit_cell[0] + dr, exit_cell[1] + dc) for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1))
                  if 0 <= exit_cell[0] + dr < 7 and 0 <= exit_cell[1] + dc < 7
                  and maze.grid[exit_cell[0] + dr, exit_cell[1] + dc] == FREE)
    rng = np.random.default_rng(2)
    cells = [tuple(int(v) for v in maze.random_walk(maze.cell_state(*beside), 6, rng).extra_values[:2])
             for _ in range(100)]
    assert exit_cell not in cells  # a walk that steps onto the exit returns the cell before it
    assert beside in cells


def test_maze100_ships_eight_keyframes_on_free_cells():
    from trl_sim.maze import load_keyframes
    maze = Maze(100)
    frames = load_keyframes(maze)
    assert len(frames) == 8
    assert len({tuple(s.extra_values[:2]) for _, s in frames}) == 8


def test_bad_maze_keyframes_are_refused(tmp_path):
    from trl_sim.maze import load_keyframes
    bad = tmp_path / 'k.yaml'
    for text, needle in (('[]', 'non-empty list'),
                         ('- {name: a, extras: {row: 1, col: 1}}', r'keyframe 0 \(a\).*is a wall'),
                         ('- {name: a, extras: {x: 1}}', r"unknown extra \['x'\]"),
                         ('- {name: a, cell: [1, 1]}', 'an entry is a mapping')):
        bad.write_text(text)
        with pytest.raises(ValueError, match=needle):
            load_keyframes(Maze(7), bad)


def test_misleading_keyframes_lie_on_detours_far_from_the_solution_path_and_apart():
    """The keyframes experiment's misleading states: free cells off the start-exit shortest path (each a real
    detour: walking there from the path's nearest cell takes the given steps), placeable, at least n / 4 apart."""
    from trl_sim.maze import misleading_keyframes
    maze = Maze(40)
    path = {maze.start}
    cell = maze.start
    for a in solve(maze):
        cell = (cell[0] + MOVES[a][0], cell[1] + MOVES[a][1])
        path.add(cell)
    named = misleading_keyframes(maze, 4)
    cells = [tuple(int(v) for v in s.extra_values[:2]) for _, s in named]  # extras row, col, steps
    assert len(set(cells)) == 4 and not set(cells) & path
    assert all(abs(a[0] - b[0]) + abs(a[1] - b[1]) >= 10 for i, a in enumerate(cells) for b in cells[i + 1:])
    for (name, state), (r, c) in zip(named, cells):
        maze.set_state(state)  # placeable
        assert maze.pos == (r, c) and name.startswith('misleading')
        off = int(name.split('_')[3])
        assert off >= 10  # deep in a dead end, not next to the path
    with pytest.raises(ValueError, match='detour cells'):
        misleading_keyframes(Maze(5, layout_seed=0), 4, min_apart=10)


def _path_cells(maze):
    cells, cell = [maze.start], maze.start
    for a in solve(maze):
        cell = (cell[0] + MOVES[a][0], cell[1] + MOVES[a][1])
        cells.append(cell)
    return cells


def test_path_keyframes_sit_evenly_on_the_shortest_path_as_maze100s_shipped_set_does():
    """k / (K + 1) of the way along the start-exit shortest path. On maze100 with K = 8 each lies within one step
    (along that path) of the shipped keyframe of the same name, which were placed the same way by hand."""
    from trl_sim.maze import load_keyframes, path_keyframes
    maze = Maze(100)
    index = {cell: i for i, cell in enumerate(_path_cells(maze))}
    steps = len(index) - 1
    made, shipped = path_keyframes(maze, 8), load_keyframes(maze)
    for k, ((name, state), (ship_name, ship_state)) in enumerate(zip(made, shipped), start=1):
        here = index[tuple(int(v) for v in state.extra_values[:2])]
        there = index[tuple(int(v) for v in ship_state.extra_values[:2])]
        assert name == ship_name == f'{k}/9 of the way'
        assert here == round(k * steps / 9) and abs(here - there) <= 1
    small = Maze(11, 200, layout_seed=1)  # the keyframes pilot's layout (docs/results.md): 38 steps
    cells = [tuple(int(v) for v in s.extra_values[:2]) for _, s in path_keyframes(small, 2)]
    assert [_path_cells(small).index(c) for c in cells] == [13, 25]
    assert small.pos == small.start  # the agent's cell is kept


def test_path_keyframes_refuse_a_count_the_path_cannot_hold():
    from trl_sim.maze import path_keyframes
    with pytest.raises(ValueError, match='count = 0, must be >= 1'):
        path_keyframes(Maze(7), 0)
    with pytest.raises(ValueError, match='too short for 40 keyframes'):
        path_keyframes(Maze(7), 40)


def _walk_cells(named):
    return [tuple(int(v) for v in s.extra_values[:2]) for _, s in named]


@pytest.mark.parametrize('n,seed', [(11, 1), (40, None)])
def test_demonstrations_walk_from_the_start_to_the_exit_one_move_at_a_time(n, seed):
    """The demonstrations experiment's trajectories (trl_sim.maze.demonstration): the reasonable one is the
    solver's path; the unreasonable one also passes every detour cell, and neither passes the exit before its
    end (a demonstrator at the exit is done)."""
    from trl_sim.maze import demonstration, misleading_keyframes
    maze = Maze(n, layout_seed=seed)
    detours = _walk_cells(misleading_keyframes(maze, 2, before_exit=True))
    for named, trips in ((demonstration(maze), []), (demonstration(maze, detours), detours)):
        walk = _walk_cells(named)
        assert walk[0] == maze.start and walk[-1] == maze.exit and maze.exit not in walk[:-1]
        for a, b in zip(walk[:-1], walk[1:]):
            assert abs(a[0] - b[0]) + abs(a[1] - b[1]) == 1 and maze.grid[b] == FREE
        assert all(cell in walk for cell in trips)
        assert all(s.extra_values[2] == 0 for _, s in named)
    assert len(demonstration(maze)) == len(solve(maze)) + 1
    # each side trip goes there and back: the unreasonable walk is longer by twice each trip's length (the steps
    # off the path that misleading_keyframes names)
    trips = [int(name.split('_')[3]) for name, _ in misleading_keyframes(maze, 2, before_exit=True)]
    assert len(demonstration(maze, detours)) == len(demonstration(maze)) + 2 * sum(trips)


def test_a_detour_the_walk_cannot_reach_before_the_exit_is_refused():
    from trl_sim.maze import demonstration, misleading_keyframes
    maze = Maze(11, layout_seed=1)  # maze11: its farthest dead ends lie beyond the exit
    beyond = _walk_cells(misleading_keyframes(maze, 1))[0]
    with pytest.raises(ValueError, match=rf'detour cell \[{beyond[0]}, {beyond[1]}\] is not a free cell a walk'):
        demonstration(maze, [beyond])
    wall = next((r, c) for r in range(11) for c in range(11) if maze.grid[r, c] == WALL)
    with pytest.raises(ValueError, match='is not a free cell'):
        demonstration(maze, [wall])
    before = _walk_cells(misleading_keyframes(maze, 2, before_exit=True))
    assert beyond not in before and all(cell in _walk_cells(demonstration(maze, before)) for cell in before)
