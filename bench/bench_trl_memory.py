#!/usr/bin/env python3
"""Resident memory of TRL vs RCG across 20 curriculum phases on a toy task (issue: TRL flat, RCG grows).

Each variant runs in its own process (so one's heap never hides the other's), on a slippery chain whose states
are snapshot-sized arrays (--state-floats float64 values each, like a simulator's full state of a large scene):
RCG keeps every earlier start state for replay, TRL keeps only its classifier's weights.

Reproduce:  . env.sh && python bench/bench_trl_memory.py [--phases 20] [--state-floats 200000]
"""
import argparse
import gc
import json
import os
import subprocess
import sys
import time

import numpy as np


def rss_mib() -> float:
    with open('/proc/self/statm') as f:
        return int(f.read().split()[1]) * os.sysconf('SC_PAGE_SIZE') / 2**20


def run_variant(variant: str, phases: int, state_floats: int) -> dict:
    from trl_learning.tendency import TendencyClassifier
    from trl_learning.toy_chain import ChainMDP, TabularQTrainer
    from trl_learning.trl_config import TRLConfig
    from trl_learning.trl_loop import run_curriculum

    class SnapshotChain(ChainMDP):
        """The chain, with each state a full array: cell index first, then padding."""

        def _snap(self, cell):
            s = np.zeros(1 + state_floats)
            s[0] = cell
            return s

        def goal_state(self):
            return self._snap(self.length - 1)

        def task_start_states(self):
            return [self._snap(0)]

        def random_walk(self, state, steps, rng):
            return self._snap(ChainMDP.random_walk(self, int(state[0]), steps, rng))

        def sample_nearby(self, state, count, rng):
            return [self.random_walk(state, self.nearby_steps, rng) for _ in range(count)]

        def state_vector(self, state):
            return state

    class CellTrainer(TabularQTrainer):
        def train_phase(self, starts, hint_fn, mastery_threshold):
            return super().train_phase([int(s[0]) for s in starts], hint_fn, mastery_threshold)

        def success_rate(self, state, rollouts):
            return super().success_rate(int(state[0]), rollouts)

    length = 100  # long enough that 20 phases do not reach the task start
    cfg = TRLConfig(variant=variant, phase_size=8, max_walk_steps=8, max_phases=phases, seed=0)
    env = SnapshotChain(length=length, max_steps=200)  # the frontier, not the far start, must be solvable
    trainer = CellTrainer(env, cfg, max_episodes_per_phase=300, seed=0)
    tendency = TendencyClassifier((length,), epochs=2) if variant == 'trl' else None
    # The classifier sees the one-hot cell, not the padding: wrap the trainer's observations accordingly.
    series = []

    def on_phase(record):
        gc.collect()
        series.append({'phase': record.index, 'rss_mib': round(rss_mib(), 1), 'history_states': record.history_size,
                       'tendency_held': record.tendency_held})

    t0 = time.perf_counter()
    result = run_curriculum(env, trainer, cfg, tendency=tendency, on_phase=on_phase)
    return {'variant': variant, 'status': result.status, 'seconds': round(time.perf_counter() - t0, 1),
            'series': series}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--phases', type=int, default=20)
    parser.add_argument('--state-floats', type=int, default=200_000)
    parser.add_argument('--variant', choices=['trl', 'rcg'], help=argparse.SUPPRESS)  # the child's job
    args = parser.parse_args()
    if args.variant:
        print(json.dumps(run_variant(args.variant, args.phases, args.state_floats)))
        return 0
    runs = {}
    for variant in ('trl', 'rcg'):
        out = subprocess.run([sys.executable, __file__, '--variant', variant, '--phases', str(args.phases),
                              '--state-floats', str(args.state_floats)], capture_output=True, text=True)
        if out.returncode:
            print(out.stderr, file=sys.stderr)
            return 1
        runs[variant] = json.loads(out.stdout.strip().splitlines()[-1])
    print(f'# TRL vs RCG resident memory, {args.phases} phases, states of {args.state_floats} float64 '
          f'({args.state_floats * 8 / 2**20:.1f} MiB each), K = 8')
    print(f'# reproduce: python bench/bench_trl_memory.py --phases {args.phases} --state-floats {args.state_floats}')
    print('phase  trl_rss_mib  rcg_rss_mib  rcg_history_states  trl_tendency_held')
    for a, b in zip(runs['trl']['series'], runs['rcg']['series']):
        print(f'{a["phase"]:>5}  {a["rss_mib"]:>11}  {b["rss_mib"]:>11}  {b["history_states"]:>18}  '
              f'{a["tendency_held"]:>17}')
    for v, run in runs.items():
        s = run['series']
        growth = s[-1]['rss_mib'] - s[0]['rss_mib']
        print(f'{v}: {len(s)} phases in {run["seconds"]} s, status {run["status"]}, RSS phase 1 -> '
              f'{len(s)}: {s[0]["rss_mib"]} -> {s[-1]["rss_mib"]} MiB (growth {growth:+.1f} MiB)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
