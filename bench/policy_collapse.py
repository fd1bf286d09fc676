#!/usr/bin/env python3
"""Whether a run's policy collapsed to the uniform one, and when: from its TensorBoard scalars.

For each run folder given, reads <run>/tensorboard (loss/entropy, episode/success and episode/hint_rate per
episode; the folder is not committed, so --save writes them to <run>/policy_entropy.csv, which is, and is read when
tensorboard/ is absent) and prints the policy's entropy, success rate and hint rate (variant trl: the share of
steps that reached a state not revisited, so the share that earned a tendency term) per window of env steps; the
windows where the policy stalled (hint rate below 0.1 with the entropy at least 0.2 below uniform: a confident
policy that keeps coming back to the same views); and the env step from which the entropy stayed within 0.005 of
ln(actions) to the run's end (a policy that acts uniformly at random, with no way back: a uniform policy on maze40
never reaches the exit, so no reward comes to pull it away). The number of actions is read from the run's task.
docs/results.md has what it showed on maze40.

Reproduce:  . env.sh && python bench/policy_collapse.py results/maze40-batch8-k10/maze40-2* [--window 250000]
No goal number: a measurement of runs already made.
"""
import argparse
import csv
import math
import pathlib
import sys


SAVED = 'policy_entropy.csv'  # env_steps, entropy, success, hint_rate: one row per episode
COLUMNS = {'loss/entropy': 'entropy', 'episode/success': 'success', 'episode/hint_rate': 'hint_rate'}


def scalars(run_dir: pathlib.Path, tag: str) -> list:
    if not (run_dir / 'tensorboard').is_dir():
        with (run_dir / SAVED).open() as f:  # files saved before hint_rate was: none
            return [(int(row['env_steps']), float(row[COLUMNS[tag]])) for row in csv.DictReader(f)
                    if row.get(COLUMNS[tag]) not in (None, '')]
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
    events = EventAccumulator(str(run_dir / 'tensorboard'), size_guidance={'scalars': 0})
    events.Reload()
    return [(e.step, e.value) for e in events.Scalars(tag)] if tag in events.Tags()['scalars'] else []


def save(run_dir: pathlib.Path, entropy: list, success: list, hint_rate: list) -> None:
    hints = hint_rate or [(s, '') for s, _ in entropy]
    with (run_dir / SAVED).open('w', newline='') as f:
        out = csv.writer(f)
        out.writerow(['env_steps', 'entropy', 'success', 'hint_rate'])
        out.writerows((s, f'{e:.4f}', f'{w:g}', h if h == '' else f'{h:.4f}')
                      for (s, e), (_, w), (_, h) in zip(entropy, success, hints))


def mean_in(series: list, lo: int, hi: int, skip_zero: bool = False):
    values = [v for s, v in series if lo <= s < hi and not (skip_zero and v == 0)]
    return sum(values) / len(values) if values else None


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
        hint_rate = scalars(run, 'episode/hint_rate')
        if args.save:
            save(run, entropy, success, hint_rate)
        print(f'{run}: {len(entropy)} episodes; uniform entropy ln {actions} = {uniform:.3f}')
        stalled = []
        for lo in range(0, entropy[-1][0] + 1, args.window):
            hi = lo + args.window
            e = mean_in(entropy, lo, hi, skip_zero=True)  # 0: an episode no update learned from
            w, h = mean_in(success, lo, hi), mean_in(hint_rate, lo, hi)
            if e is not None:
                n = sum(lo <= s < hi for s, _ in success)
                print(f'  {lo:>10,}  entropy {e:.3f}  success {w:.2f}  '
                      f'hint rate {"-" if h is None else f"{h:.2f}"}  episodes {n}')
                if h is not None and h < 0.1 and e < uniform - 0.2:
                    stalled.append(lo)
        print(f'  stalled in the windows from {", ".join(f"{lo:,}" for lo in stalled)}' if stalled else
              '  no stalled window')
        at = collapsed_from(entropy, uniform)
        print(f'  collapsed to uniform from env step {at:,} to the end' if at is not None else '  no collapse')
    print(f'reproduce: python bench/policy_collapse.py {" ".join(args.runs)}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
