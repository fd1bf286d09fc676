#!/usr/bin/env python3
"""A3C training throughput on the paper's Maze with 1 and 2 worker processes, measured side by side.

Rate = env steps between the first and the last finished episode / the wall time between them, so process
start-up is not counted. Each worker runs one torch thread (OMP_NUM_THREADS=1 equivalent). Goal: 2 workers on
2 cores give close to 2x the steps of 1 (workers must not serialise each other).

Reproduce:  . env.sh && python bench/bench_a3c_workers.py [--steps-per-worker 6000] [--maze 40]
"""
import argparse
import sys
import time


def measure(workers: int, steps_per_worker: int, maze: int) -> dict:
    from trl_learning.a3c import A3C, A3CConfig
    from trl_sim.maze import MazeFactory
    a3c = A3C(A3CConfig(workers=workers), (5, 9, 9), 4)
    t0 = time.time()
    outcomes = a3c.train(MazeFactory(maze, max_steps=100), workers * steps_per_worker)
    wall = time.time() - t0
    first, last = outcomes[0], outcomes[-1]
    rate = (last.global_steps - first.global_steps) / max(1e-9, last.wall_time - first.wall_time)
    return {'workers': workers, 'steps': a3c.global_steps, 'episodes': len(outcomes), 'wall_s': wall,
            'steps_per_s': rate}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--steps-per-worker', type=int, default=6000)
    parser.add_argument('--maze', type=int, default=40)
    args = parser.parse_args()
    rows = [measure(w, args.steps_per_worker, args.maze) for w in (1, 2)]
    print(f'# A3C on maze{args.maze} (max 100 steps an episode), maze network of App. D, t_max 20')
    print(f'# reproduce: python bench/bench_a3c_workers.py --steps-per-worker {args.steps_per_worker} '
          f'--maze {args.maze}')
    for r in rows:
        print(f'workers={r["workers"]}  env steps/s={r["steps_per_s"]:8.1f}  ({r["steps"]} steps, '
              f'{r["episodes"]} episodes, {r["wall_s"]:.1f} s with start-up)')
    print(f'ratio 2 workers / 1 worker: {rows[1]["steps_per_s"] / rows[0]["steps_per_s"]:.2f} (ideal 2.00 on 2 cores)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
