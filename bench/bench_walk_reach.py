#!/usr/bin/env python3
"""How far the curriculum's random walks (paper Alg. 2, RandomWalk) carry a start state in a maze.

From cells on the shortest path at a given distance from the exit, take random walks of x steps with the
curriculum's own code (trl_learning.driver_env.DriverCurriculumEnv.random_walk over the in-process maze), by
each walk rule (curriculum_node's walk_rule: 'uniform', the paper's, where a walk into the exit keeps the state
before it; 'self_avoiding'), and measure where they end: the breadth-first distance to the exit, against the
task start's. This is the ground under docs/results.md's reading of the maze40 runs (every extension 'easy'):
a candidate is only as much harder than P_i as its walk carried it away from the exit.

Reproduce:  . env.sh && python bench/bench_walk_reach.py [--maze 40] [--walks 400] [--seed 0]
Prints, for each rule, origin and walk length, the mean and 90th percentile of the gain in distance to the exit
(end minus origin, in steps of the shortest path) and the share of walks that ended farther than the origin.
No goal number: a measurement that explains one.
"""
import argparse
import collections

import numpy as np


def distances_to_exit(maze) -> dict:
    """Breadth-first distance (steps) from every free cell to the exit."""
    from trl_sim.maze import MOVES, FREE
    dist = {maze.exit: 0}
    queue = collections.deque([maze.exit])
    while queue:
        r, c = queue.popleft()
        for dr, dc in MOVES:
            nxt = (r + dr, c + dc)
            if 0 <= nxt[0] < maze.n and 0 <= nxt[1] < maze.n and maze.grid[nxt] == FREE and nxt not in dist:
                dist[nxt] = dist[(r, c)] + 1
                queue.append(nxt)
    return dist


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--maze', type=int, default=40, help='maze size N (40 and 100 ship their layouts)')
    p.add_argument('--walks', type=int, default=400, help='random walks per origin and length')
    p.add_argument('--seed', type=int, default=0)
    p.add_argument('--lengths', type=int, nargs='+', default=[10, 20, 40, 80, 160, 320],
                   help='walk lengths x (maze40 config: x_max 20, easy walks up to easy_walk_limit x x_max)')
    args = p.parse_args(argv)
    from trl_learning.driver_env import WALK_RULES, DriverCurriculumEnv, TaskDriver
    from trl_sim.goals import goal_state
    from trl_sim.maze import make_maze, _solution_path
    maze = make_maze(args.maze)
    dist = distances_to_exit(maze)
    path = _solution_path(maze)  # start ... exit
    total = dist[maze.start]
    print(f'maze{maze.n}: the task start is {total} steps from the exit on the shortest path; '
          f'{args.walks} walks per row below (seed {args.seed})')
    print(f'{"walk_rule":>14} {"origin (steps to exit)":>24} {"walk x":>7} {"mean gain":>10} {"p90 gain":>9} '
          f'{"farther":>8}')
    for rule in WALK_RULES:
        env = DriverCurriculumEnv(TaskDriver(maze), goal_state(maze), walk_rule=rule)
        rng = np.random.default_rng(args.seed)
        for frac in (0.0, 0.1, 0.25, 0.5):
            origin = path[len(path) - 1 - max(1, int(round(frac * total)))]
            state = env.fresh(maze.cell_state(*origin))
            d0 = dist[origin]
            for x in args.lengths:
                gains = []
                for _ in range(args.walks):
                    end = env.random_walk(state, x, rng)
                    row, col = int(end.extra_values[0]), int(end.extra_values[1])
                    gains.append(dist[(row, col)] - d0)
                gains = np.asarray(gains)
                print(f'{rule:>14} {d0:>24} {x:>7} {gains.mean():>10.1f} {np.percentile(gains, 90):>9.0f} '
                      f'{(gains > 0).mean():>7.0%}')
    print(f'command: python bench/bench_walk_reach.py --maze {args.maze} --walks {args.walks} --seed {args.seed}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
