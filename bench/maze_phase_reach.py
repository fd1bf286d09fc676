#!/usr/bin/env python3
"""How far a maze run's curriculum got: each phase's start states, in steps from the exit (breadth-first).

For every run folder given (a `trl train` run on a maze task), reads phases.csv and phase_states.csv and prints,
per phase, when it formed (env steps, from the phases' accounting), its extension's status and candidates, and
the min / mean / max breadth-first distance of its start states to the exit, against the task start's. This is
the gauge docs/results.md uses for the maze40 runs: a curriculum is as far as its last phase's states.

Reproduce:  . env.sh && python bench/maze_phase_reach.py results/maze40-batch4/maze40-*
No goal number: a measurement of runs already made.
"""
import argparse
import csv
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from bench_walk_reach import distances_to_exit  # noqa: E402


def phase_reach(run_dir: pathlib.Path) -> list:
    """One row per phase: index, source, status, candidates, env steps by its end, (min, mean, max) distance."""
    from trl_sim.maze import make_maze
    from trl_sim.sim_config import SimNodeConfig
    from trl_tools import launch_plan
    spec = launch_plan.read_run_config(run_dir)
    sim = spec.typed(SimNodeConfig, 'sim_node')
    if not sim.task.startswith('maze'):
        raise ValueError(f'{run_dir}: task {sim.task}, not a maze')
    maze = make_maze(int(sim.task[4:]), seed=None if sim.seed < 0 else sim.seed)
    dist = distances_to_exit(maze)
    cells = {}
    with (run_dir / 'phase_states.csv').open() as f:
        for row in csv.DictReader(f):
            cells.setdefault(int(row['phase_index']), []).append(dist[(int(row['row']), int(row['col']))])
    rows, steps = [], 0
    with (run_dir / 'phases.csv').open() as f:
        for row in csv.DictReader(f):
            i = int(row['phase_index'])
            steps += int(row.get('train_env_steps') or 0) + int(row.get('measure_env_steps') or 0)
            d = cells.get(i, [0])
            rows.append((i, row['source'], row['extension_status'] or '-', int(row['candidates']), steps,
                         (min(d), sum(d) / len(d), max(d))))
    return rows, dist[maze.start]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('runs', nargs='+', help='run folders of maze runs')
    args = p.parse_args(argv)
    for run in args.runs:
        rows, total = phase_reach(pathlib.Path(run))
        print(f'{run}: the task start is {total} steps from the exit')
        print(f'{"phase":>5} {"source":>10} {"status":>8} {"candidates":>10} {"env steps":>10} {"min":>4} '
              f'{"mean":>6} {"max":>4}')
        for i, source, status, candidates, steps, (lo, mean, hi) in rows:
            print(f'{i:>5} {source:>10} {status:>8} {candidates:>10} {steps:>10,} {lo:>4} {mean:>6.1f} {hi:>4}')
    print(f'reproduce: python bench/maze_phase_reach.py {" ".join(args.runs)}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
