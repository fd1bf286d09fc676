#!/usr/bin/env python3
"""A long training on a busy machine: does the run survive? (issue: long runs that survive)

Starts `--hogs` busy-loop processes (default 2: both cores of this machine taken) and, beside them,
`trl train <task>` with a time budget of `--minutes`. A run death is any end other than the budget running
out or the curriculum finishing: a node that died, a call that never got an answer. Prints the outcome, how far
the curriculum came, env steps, the retries the calls needed ("sent again" warnings in the node logs), the
repeated requests the servers answered from their reply caches, and the load average.

Reproduce:  . env.sh && python bench/bench_busy_training.py [--task maze40] [--minutes 30] [--hogs 2]
"""
import argparse
import json
import os
import pathlib
import re
import subprocess
import sys
import tempfile
import time

REPO = pathlib.Path(__file__).resolve().parents[1]
BUDGET_LINE = 'the time budget'


def _hog():
    return subprocess.Popen([sys.executable, '-c', 'while True: pass'], start_new_session=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--task', default='maze40')
    ap.add_argument('--minutes', type=float, default=30.0)
    ap.add_argument('--hogs', type=int, default=2)
    ap.add_argument('--runs', default='', help='folder for the run (default: a temporary one)')
    args = ap.parse_args(argv)
    runs = pathlib.Path(args.runs or tempfile.mkdtemp(prefix='trl-busy-'))
    hogs = [_hog() for _ in range(args.hogs)]
    loads = []
    started = time.monotonic()
    log = runs / 'launcher.log'
    runs.mkdir(parents=True, exist_ok=True)
    try:
        with open(log, 'w') as out:
            train = subprocess.Popen([str(REPO / 'trl'), 'train', args.task, '--runs', str(runs), '--max-minutes',
                                      str(args.minutes)], stdout=out, stderr=subprocess.STDOUT,
                                     start_new_session=True)
            while train.poll() is None:
                time.sleep(10)
                loads.append(os.getloadavg()[0])
    finally:
        for h in hogs:
            h.kill()
    wall = time.monotonic() - started
    text = log.read_text(errors='replace')
    lines = [line for line in text.splitlines() if line.strip()]
    end = lines[-1] if lines else ''
    budget_end = BUDGET_LINE in text
    died = train.returncode not in (0,) and not budget_end
    run_dir = next(iter(sorted(runs.glob(f'{args.task}-*'))), None)
    node_logs = '\n'.join(p.read_text(errors='replace') for p in (run_dir / 'logs').glob('*.log')) if run_dir else ''
    retries = len(re.findall(r'sent again', node_logs))
    status = json.loads((run_dir / 'status.json').read_text()) if run_dir and (run_dir / 'status.json').exists() \
        else {}
    steps = 0
    if run_dir and (run_dir / 'metrics.csv').exists():
        rows = (run_dir / 'metrics.csv').read_text().splitlines()
        steps = int(rows[-1].split(',')[1]) if len(rows) > 1 else 0
    print(f'bench_busy_training: {args.task}, {args.hogs} busy-loop hogs, budget {args.minutes:.0f} min')
    print(f'  wall time {wall / 60:.1f} min, exit code {train.returncode}, '
          f'{"ended by the time budget" if budget_end else "ended"}: {end}')
    print(f'  run deaths: {int(died)}')
    print(f'  curriculum: phase {status.get("phase_index")} ({status.get("state")}), env steps {steps:,} '
          f'({steps / max(wall, 1):.0f}/s)')
    print(f'  retries (calls sent again after a lost or late reply): {retries}; refused reports: '
          f'{status.get("refused_outcomes", 0)}')
    if loads:
        print(f'  load average (1 min): mean {sum(loads) / len(loads):.1f}, max {max(loads):.1f}')
    print(f'  run folder: {run_dir}')
    print(f'reproduce: . env.sh && python bench/bench_busy_training.py --task {args.task} --minutes {args.minutes:g} '
          f'--hogs {args.hogs}')
    return 1 if died else 0


if __name__ == '__main__':
    sys.exit(main())
