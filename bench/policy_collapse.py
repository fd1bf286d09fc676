#!/usr/bin/env python3
"""Whether a run's policy collapsed to the uniform one, and when: from its TensorBoard scalars.

For each run folder given, reads <run>/tensorboard (loss/entropy and episode/success per episode; the folder is not
committed, so --save writes them to <run>/policy_entropy.csv, which is, and is read when tensorboard/ is absent) and
prints the
policy's entropy and success rate per window of env steps, and the env step from which the entropy stayed
within 0.005 of ln(actions) to the run's end (a policy that acts uniformly at random, with no way back: a
uniform policy on maze40 never reaches the exit, so no reward comes to pull it away). The number of actions is
read from the run's task. docs/results.md has what it showed on maze40.

Reproduce:  . env.sh && python bench/policy_collapse.py results/maze40-batch8-k10/maze40-2* [--window 250000]
No goal number: a measurement of runs already made.
"""
import argparse
import csv
import math
import pathlib
import sys


SAVED = 'policy_entropy.csv'  # env_steps, entropy, success: one row per episode


def scalars(run_dir: pathlib.Path, tag: str) -> list:
    if not (run_dir / 'tensorboard').is_dir():
        column = {'loss/entropy': 'entropy', 'episode/success': 'success'}[tag]
        with (run_dir / SAVED).open() as f:
            return [(int(row['env_steps']), float(row[column])) for row in csv.DictReader(f)]
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
    events = EventAccumulator(str(run_dir / 'tensorboard'), size_guidance={'scalars': 0})
    events.Reload()
    return [(e.step, e.value) for e in events.Scalars(tag)]


def save(run_dir: pathlib.Path, entropy: list, success: list) -> None:
    with (run_dir / SAVED).open('w', newline='') as f:
        out = csv.writer(f)
        out.writerow(['env_steps', 'entropy', 'success'])
        out.writerows((s, f'{e:.4f}', f'{w:g}') for (s, e), (_, w) in zip(entropy, success))


def collapsed_from(entropy: list, uniform: float, tolerance: float = 0.005):
    """The first env step of the run's last stretch of near-uniform entropy, if it reaches the end; else None."""
    start = None
    for step, value in reversed(entropy):
        if value == 0:  # an episode no update learned from (measure_only) logs none
            continue
        if value < uniform - tolerance:
            break
        start = step
    return start


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('runs', nargs='+', help='run folders')
    p.add_argument('--window', type=int, default=250000, help='env steps per printed window')
    p.add_argument('--save', action='store_true', help=f'write <run>/{SAVED} from the TensorBoard scalars')
    args = p.parse_args(argv)
    from trl_sim.sim_config import SimNodeConfig
    from trl_sim.tasks import make_task
    from trl_tools import launch_plan
    for run in map(pathlib.Path, args.runs):
        sim = launch_plan.read_run_config(run).typed(SimNodeConfig, 'sim_node')
        actions = make_task(sim.task).action_spec.num_actions
        uniform = math.log(actions)
        entropy, success = scalars(run, 'loss/entropy'), scalars(run, 'episode/success')
        if args.save:
            save(run, entropy, success)
        print(f'{run}: {len(entropy)} episodes; uniform entropy ln {actions} = {uniform:.3f}')
        for lo in range(0, entropy[-1][0] + 1, args.window):
            e = [v for s, v in entropy if lo <= s < lo + args.window and v > 0]  # 0: no update (measure_only)
            w = [v for s, v in success if lo <= s < lo + args.window]
            if e:
                print(f'  {lo:>10,}  entropy {sum(e) / len(e):.3f}  success {sum(w) / len(w):.2f}  episodes {len(e)}')
        at = collapsed_from(entropy, uniform)
        print(f'  collapsed to uniform from env step {at:,} to the end' if at is not None else '  no collapse')
    print(f'reproduce: python bench/policy_collapse.py {" ".join(args.runs)}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
