"""The learning-from-demonstration baselines (trl_learning.demonstrations), each by its defining rule:
data-efficient RL's start distribution over the demonstration, PBRS's potential-based shaping (it telescopes
along any path, and the greedy policy of a small MDP is the same with and without it), and the demonstration's
loading (a state the driver refuses is refused, named). Pure Python; the maze is trl_sim's."""
import numpy as np
import pytest

from trl_common.state_files import save_states
from trl_learning.a3c import A3CConfig, Rollout, Worker
from trl_learning.demonstrations import (DemonstrationPotential, DemonstrationStarts, PotentialShaperFactory,
                                         PotentialShaping, baseline_parts, demonstration_files, load_demonstration,
                                         progress_weights)
from trl_learning.networks import build_network, encode_observation
from trl_sim.maze import MOVES, Maze, demonstration, misleading_keyframes

GAMMA = 0.99


def _maze7():
    return Maze(7, max_steps=100, layout_seed=7)


def _cells(named):
    return [tuple(int(v) for v in s.extra_values[:2]) for _, s in named]


def _view(maze, cell):
    return encode_observation(maze.set_state(maze.cell_state(*cell)), 'maze_codes')


# --- data-efficient RL: where episodes start ----------------------------------------------------------------------

def test_starts_are_uniform_over_the_demonstration_with_the_task_start_share():
    starts = DemonstrationStarts(['a', 'b', 'c', 'd'], task_start_share=0.25)
    rng = np.random.default_rng(0)
    draws = [starts.sample(rng) for _ in range(40_000)]
    ids = np.array([t.start_id for t in draws])
    assert all(t.state is None for t in draws if t.start_id == 0)
    assert all(t.state == 'abcd'[t.start_id - 1] for t in draws if t.start_id > 0)  # id i + 1: the i-th state
    counts = np.bincount(ids, minlength=5) / len(ids)
    # 0.25 at the task start, 0.75 / 4 each on the demonstration; 4 binomial std devs at n = 40,000 are < 0.009
    np.testing.assert_allclose(counts, [0.25, 0.1875, 0.1875, 0.1875, 0.1875], atol=0.009)


@pytest.mark.parametrize('share,task_starts', [(0.0, 0), (1.0, 500)])
def test_a_share_of_0_never_starts_at_the_task_start_and_1_always_does(share, task_starts):
    starts = DemonstrationStarts(['a', 'b'], task_start_share=share)
    rng = np.random.default_rng(1)
    assert sum(starts.sample(rng).start_id == 0 for _ in range(500)) == task_starts


@pytest.mark.parametrize('states,share,needle', [([], 0.1, 'holds no states'), (['a'], 1.5, 'must be in [0, 1]'),
                                                 (['a'], -0.1, 'must be in [0, 1]')])
def test_bad_start_distributions_are_refused(states, share, needle):
    with pytest.raises(ValueError, match=needle.replace('[', r'\[').replace(']', r'\]')):
        DemonstrationStarts(states, share)


def test_baseline_parts_pool_every_trajectory_but_its_goal_for_data_efficient():
    """Each trajectory's last state is the goal it reached: an episode from there would be won at once."""
    parts = baseline_parts('data_efficient', [['a', 'b', 'g1'], ['c', 'g2'], ['g3']], [[0] * 3, [0] * 2, [0]],
                           'maze_codes', GAMMA, 0.3)
    assert set(parts) == {'start_source'} and list(parts['start_source'].states) == ['a', 'b', 'c']
    assert parts['start_source'].task_start_share == 0.3
    with pytest.raises(ValueError, match='every trajectory of the demonstration is a single state'):
        baseline_parts('data_efficient', [['g']], [[0]], 'maze_codes', GAMMA)
    with pytest.raises(ValueError, match="baseline 'curiosity'"):
        baseline_parts('curiosity', [['a']], [[0]], 'maze_codes', GAMMA)


# --- PBRS: the potential and the shaping --------------------------------------------------------------------------

def test_progress_weights_grow_along_each_trajectory():
    np.testing.assert_allclose(progress_weights([4, 2]), [0.25, 0.5, 0.75, 1.0, 0.5, 1.0])
    with pytest.raises(ValueError, match='at least one state'):
        progress_weights([3, 0])


def test_the_potential_is_the_weight_at_a_demonstration_state_and_falls_off_away_from_it():
    maze = _maze7()
    path = _cells(demonstration(maze))
    views = [_view(maze, c) for c in path]
    phi = DemonstrationPotential.from_observations([views], sigma=1.0, scale=2.0)
    at = phi(views)
    weights = 2.0 * progress_weights([len(path)])
    assert np.all(at >= weights - 1e-12)  # at least its own weight (a later, similar view may give more)
    assert at[-1] == pytest.approx(2.0)   # the last state: the whole scale
    # a cell far off the path: every view differs in many cells, so Phi is near 0
    far = max(((r, c) for r in range(7) for c in range(7) if maze.grid[r, c] == 0),
              key=lambda cell: min(abs(cell[0] - p[0]) + abs(cell[1] - p[1]) for p in path))
    assert phi([_view(maze, far)])[0] < 0.1 * at.min()
    with pytest.raises(ValueError, match='pbrs_sigma'):
        DemonstrationPotential(np.zeros((1, 3)), np.ones(1), sigma=0.0)


def _episode_shaping(shaper, frames, terminated, cut):
    """sum_t gamma^t F_t over an episode given in rollouts cut at `cut` (a chain of shape calls)."""
    shaper.start_episode(kernel_input=frames[0])
    f = []
    bounds = [0, *cut, len(frames) - 1]
    for a, b in zip(bounds[:-1], bounds[1:]):
        last = b == len(frames) - 1
        f.extend(shaper.shape(None, np.zeros(b - a), kernel_inputs=frames[a + 1:b + 1],
                              terminated=terminated and last).shaping)
    return float(np.sum(np.asarray(f) * GAMMA ** np.arange(len(f))))


@pytest.mark.parametrize('terminated', [False, True])
def test_the_shaping_telescopes_along_any_path_across_rollouts(terminated):
    maze = _maze7()
    demo = [_view(maze, c) for c in _cells(demonstration(maze))]
    potential = DemonstrationPotential.from_observations([demo])
    rng = np.random.default_rng(3)
    free = [(r, c) for r in range(7) for c in range(7) if maze.grid[r, c] == 0]
    walk = [free[i] for i in rng.integers(len(free), size=37)]  # any path: not even a connected one
    frames = [_view(maze, c) for c in walk]
    got = _episode_shaping(PotentialShaping(potential, GAMMA), frames, terminated, cut=[5, 6, 20])
    phi = potential(frames)
    end = 0.0 if terminated else GAMMA ** (len(frames) - 1) * phi[-1]  # Phi of a terminal state is 0
    assert got == pytest.approx(end - phi[0], abs=1e-12)


def _greedy(maze, reward):
    """The optimal greedy actions of every free cell of a maze MDP (deterministic moves, the exit terminal,
    `reward(cell, next_cell)` per step), by value iteration: {cell: set of best actions}."""
    free = [(r, c) for r in range(maze.n) for c in range(maze.n) if maze.grid[r, c] == 0 and (r, c) != maze.exit]

    def nxt(cell, a):
        r, c = cell[0] + MOVES[a][0], cell[1] + MOVES[a][1]
        return (r, c) if 0 <= r < maze.n and 0 <= c < maze.n and maze.grid[r, c] == 0 else cell
    v = {cell: 0.0 for cell in free}
    for _ in range(2000):
        q = {cell: [reward(cell, nxt(cell, a)) + GAMMA * v.get(nxt(cell, a), 0.0) for a in range(4)] for cell in free}
        v = {cell: max(qs) for cell, qs in q.items()}
    return {cell: {a for a in range(4) if qs[a] > max(qs) - 1e-9} for cell, qs in q.items()}


def test_potential_based_shaping_leaves_the_greedy_policy_unchanged_and_a_bonus_does_not():
    maze = _maze7()
    dead_ends = _cells(misleading_keyframes(maze, 2, before_exit=True))
    # an unreasonable demonstration: its side trips lead into dead ends, where Phi is high
    demo = [_view(maze, c) for c in _cells(demonstration(maze, dead_ends))]
    potential = DemonstrationPotential.from_observations([demo], scale=1.0)
    phi = {}

    def p(cell):  # Phi of a state; 0 at the terminal exit
        if cell == maze.exit:
            return 0.0
        if cell not in phi:
            phi[cell] = float(potential([_view(maze, cell)])[0])
        return phi[cell]

    def task(cell, to):
        return 1.0 if to == maze.exit else 0.0
    shaper, known = PotentialShaping(potential, GAMMA), {}

    def shaping(cell, to):  # F of the transition, as the shaper gives it to the worker
        if (cell, to) not in known:
            shaper.start_episode(kernel_input=_view(maze, cell))
            f = shaper.shape(None, [0.0], kernel_inputs=[_view(maze, to)], terminated=to == maze.exit).shaping[0]
            assert f == pytest.approx(GAMMA * p(to) - p(cell), abs=1e-12)
            known[cell, to] = f
        return known[cell, to]
    plain = _greedy(maze, task)
    shaped = _greedy(maze, lambda cell, to: task(cell, to) + shaping(cell, to))
    assert shaped == plain
    # the test can tell: a shaping that is not potential-based (a bonus for arriving near the demonstration,
    # scaled so it competes with the goal) changes the greedy action of some cell
    bonus = _greedy(maze, lambda cell, to: task(cell, to) + 0.2 * p(to))
    assert bonus != plain


def test_the_shaper_takes_no_hints_and_needs_an_episode():
    shaper = PotentialShaping(DemonstrationPotential(np.zeros((1, 2)), np.ones(1)), GAMMA)
    assert shaper.hint_fn is None
    with pytest.raises(RuntimeError, match='start_episode first'):
        shaper.shape(None, [0.0], kernel_inputs=[np.zeros(2)])
    shaper.start_episode(kernel_input=np.zeros(2))
    with pytest.raises(ValueError, match='no tendency hints'):
        shaper.shape(None, [0.0], kernel_inputs=[np.zeros(2)], hints=np.zeros(1))


def test_an_a3c_worker_adds_the_shaping_and_zeroes_phi_at_the_exit():
    """A Worker with the PBRS shaper on a maze: the rollout's rewards are r_f + F, and an episode that reaches
    the exit ends with F = -Phi(s_{T-1}) (Phi 0 at the terminal state). Walked by the solver's actions."""
    maze = _maze7()
    path = _cells(demonstration(maze))
    factory = PotentialShaperFactory([[_view(maze, c) for c in path]], GAMMA, 'maze_codes')
    config = A3CConfig(t_max=100, workers=1)
    model = build_network('maze', (5, 9, 9), 4)
    worker = Worker(0, config, model, None, maze, factory())
    worker.begin_episode()
    r = Rollout([], [], None, [], [], False, False, 0.0)  # acted along the solution instead of sampled
    for a_cell, b_cell in zip(path[:-1], path[1:]):
        action = next(a for a, (dr, dc) in enumerate(MOVES) if (a_cell[0] + dr, a_cell[1] + dc) == b_cell)
        if worker.act(r, worker.x, action):
            break
    assert r.terminated and sum(r.task_rewards) == 1.0
    rewards = worker.rewards(r)
    phi = factory.potential([_view(maze, c) for c in path])
    expected = GAMMA * np.append(phi[1:-1], 0.0) - phi[:-1]
    expected[-1] += 1.0
    np.testing.assert_allclose(rewards, expected, atol=1e-12)
    assert worker.episode_hinted == 0


# --- the demonstration's files --------------------------------------------------------------------------------------

def test_load_demonstration_reads_trajectories_in_order_and_names_a_refused_state(tmp_path):
    maze = _maze7()
    template = maze.get_state()
    path = demonstration(maze)
    for k in (0, 1, 10):  # 10 after 1, not between 1 and 2
        save_states(tmp_path / f'{k}.yaml', path[:k + 2])
    (tmp_path / 'notes.yaml').write_text('not a trajectory\n')
    assert [p.name for p in demonstration_files(tmp_path)] == ['0.yaml', '1.yaml', '10.yaml']
    states, observations = load_demonstration(tmp_path, template, maze.set_state)
    assert [len(t) for t in states] == [2, 3, 12] and [len(t) for t in observations] == [2, 3, 12]
    np.testing.assert_array_equal(observations[2][-1], maze.set_state(path[11][1]))
    wall = next((r, c) for r in range(7) for c in range(7) if maze.grid[r, c] != 0)
    save_states(tmp_path / '1.yaml', [path[0], ('into the wall', maze.cell_state(*wall))])
    with pytest.raises(ValueError, match=r"1.yaml: demonstration state 1 \(into the wall\): state: cell .* is a wall"):
        load_demonstration(tmp_path, template, maze.set_state)
    with pytest.raises(ValueError, match='no demonstration'):
        demonstration_files(tmp_path / 'nowhere')
