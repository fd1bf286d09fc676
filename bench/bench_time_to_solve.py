#!/usr/bin/env python3
"""Wall time and env steps until in-process A3C solves a maze from its start, by envs_per_worker E: what
chooses a3c.envs_per_worker's default (issue: fast learner). Throughput alone does not: a worker with E lanes
makes one update per E x t_max steps, so more steps per second can mean fewer updates per step.

Each run: 2 workers, t_max 20, learning rate 1e-3, the Maze network, episodes from the task start of maze7
(layout seed 3, 100-step limit), trained in 10k-step chunks until the last 50 episodes succeed >= 80 % of the time
with a mean successful length < 36 (the smoke test's criterion, < 3 x the shortest path of 12), or the budget
runs out ("unsolved"). Seeds differ per run; E values alternate within each seed, so load drifts hit them alike.

Reproduce:  . env.sh && python bench/bench_time_to_solve.py [--envs 1 4 8 16] [--seeds 0 1 2] [--budget 150000]
"""
import argparse
import statistics
import time

import numpy as np

from trl_learning.a3c import A3C, A3CConfig


def solve(envs: int, seed: int, budget: int):
    from trl_sim.maze import MazeFactory
    t0 = time.monotonic()
    a3c = A3C(A3CConfig(workers=2, learning_rate=1e-3, seed=seed, envs_per_worker=envs), (5, 9, 9), 4)
    outcomes = []
    while a3c.global_steps < budget:
        outcomes += a3c.train(MazeFactory(7, 100, layout_seed=3), 10_000, timeout_s=900)
        last = outcomes[-50:]
        won = [o.steps for o in last if o.success]
        if np.mean([o.success for o in last]) >= 0.8 and won and np.mean(won) < 36:
            return time.monotonic() - t0, a3c.global_steps
    return None, a3c.global_steps


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--envs', type=int, nargs='+', default=[1, 4, 8, 16])
    parser.add_argument('--seeds', type=int, nargs='+', default=[0, 1, 2])
    parser.add_argument('--budget', type=int, default=150_000)
    args = parser.parse_args()
    print('# in-process A3C on maze7 from its start: wall time and env steps to the smoke criterion, by E')
    print(f'# reproduce: python bench/bench_time_to_solve.py --envs {" ".join(map(str, args.envs))} '
          f'--seeds {" ".join(map(str, args.seeds))} --budget {args.budget}')
    results = {e: [] for e in args.envs}
    for seed in args.seeds:
        for e in args.envs:
            wall, steps = solve(e, seed, args.budget)
            results[e].append((wall, steps))
            shown = f'{wall:6.1f} s' if wall is not None else 'unsolved'
            print(f'seed {seed} E = {e:2d}: {shown:>9s} {steps:8,d} env steps', flush=True)
    for e, runs in results.items():
        solved = [r for r in runs if r[0] is not None]
        if solved:
            wall = statistics.median(w for w, _ in solved)
            print(f'E = {e:2d}: solved {len(solved)}/{len(runs)}, median {wall:.1f} s, '
                  f'{statistics.median(s for _, s in solved):,.0f} env steps')
        else:
            print(f'E = {e:2d}: solved 0/{len(runs)} within {args.budget:,} env steps')


if __name__ == '__main__':
    main()
