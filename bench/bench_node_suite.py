#!/usr/bin/env python3
"""The node suite's costs, measured side by side in one run:

1. Training throughput: env steps/s of the same A3C learner (maze network, t_max 20, 2 workers, maze7 with
   layout seed 3, episodes from the task start) in-process vs. through the node suite (policy_node stepping two
   sim_nodes over services), and the ratio (goal >= 0.5). Also the full TRL suite (curriculum, tendency hints,
   submitted episodes). Rate = env steps between the first and the last finished episode / the wall time
   between them, so process start-up is not counted.
2. Tendency-service latency: one EvaluateTendency call with a batch of 20 observations (9 x 9 Maze codes and
   64 x 64 rgb8), median and 90th percentile of 200 calls, from another process.
3. The default `trl train` (maze7): wall time and env steps until the curriculum is done, and the final
   success rate from the task start (skip with --skip-train; it takes minutes).

With --envs E1 E2 ... each throughput figure is measured at every E (a3c.envs_per_worker: each worker acts for
E environments, and through the suite each worker's sim node hosts them, -p envs:=E), in-process and through the
suite side by side, with the suite's ratio to the in-process figure at the same E (issue 12's goal for the full
TRL suite: >= 0.7).

Reproduce:  . env.sh && python bench/bench_node_suite.py [--steps 12000] [--skip-train] [--envs 1 8]
            [--skip-latency]
"""
import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time


REPO = pathlib.Path(__file__).resolve().parents[1]
LIB = REPO / 'ros2_ws' / 'install'


def _rate_from(rows):
    first, last = rows[0], rows[-1]
    return (last[1] - first[1]) / max(1e-9, last[0] - first[0])


def in_process(steps: int, envs: int = 1) -> float:
    from trl_learning.a3c import A3C, A3CConfig
    from trl_sim.maze import MazeFactory
    a3c = A3C(A3CConfig(workers=2, envs_per_worker=envs, learning_rate=1e-3), (5, 9, 9), 4)
    outcomes = a3c.train(MazeFactory(7, max_steps=100, layout_seed=3), steps)
    return _rate_from([(o.wall_time, o.global_steps) for o in outcomes])


def _metrics_rate(path: pathlib.Path) -> float:
    import csv
    with open(path, newline='') as f:
        rows = [(float(r['wall_time']), int(r['env_steps'])) for r in csv.DictReader(f)]
    return _rate_from(rows)


def through_suite(steps: int, tmp: pathlib.Path, variant: str, envs: int = 1) -> float:
    """Only the nodes the variant needs, started like trl train does; policy_node stops after `steps`."""
    from trl_tools import launch_plan
    from trl_tools.supervisor import Supervisor
    run = tmp / f'suite-{variant}-e{envs}'
    cfg = launch_plan.resolve(launch_plan.task_config('maze7'), run, workers=2, variant=variant, envs=envs)
    run.mkdir(parents=True)
    from trl_tools.train import write_task_files
    write_task_files(cfg, run)
    policy = cfg.params('policy_node')
    policy.update(max_env_steps=steps, checkpoint_every_steps=steps)
    if variant == 'plain':
        policy['curriculum'] = ''  # episodes from the task start: the same work as the in-process learner
    launch_plan.write_params(cfg, run / 'params.yaml')
    nodes = [n for n in launch_plan.plan(cfg) if variant != 'plain' or n.name.startswith(('sim_worker', 'policy'))]
    sup = Supervisor(run, run / 'params.yaml')
    try:
        for spec in nodes:
            sup.start(spec)
        policy_proc = next(r for r in sup.running if r.spec.name == 'policy_node')
        code = sup.wait(policy_proc, 1800)
        if code != 0:
            raise RuntimeError(f'policy_node exited with {code}: {(run / "logs/policy_node.log").read_text()[-800:]}')
    finally:
        sup.stop_all()
    return _metrics_rate(run / 'metrics.csv')


def tendency_latency(tmp: pathlib.Path, calls: int = 200) -> dict:
    import numpy as np
    from trl_msgs.srv import EvaluateTendency
    sys.path.insert(0, str(REPO / 'tests'))
    from helpers.ros_proc import call_service, ros_client, start_process, stop_process
    from trl_common.ros.convert import observation_msg
    exe = str(LIB / 'trl_learning/lib/trl_learning/tendency_node')
    out = {}
    for label, shape, encoding, extra in (('maze 9x9 mono8', [9, 9], 'mono8', []),
                                          ('64x64 rgb8', [64, 64, 3], 'rgb8', [])):
        proc = start_process([exe, '--ros-args', '-r', '__ns:=/bench', '-p', "task_spec:=''",
                              '-p', f'obs_shape:={shape}',
                              '-p', f'encoding:={encoding}', *extra], tmp / f'tendency-{encoding}.log')
        try:
            with ros_client('bench_tendency') as (node, executor):
                client = node.create_client(EvaluateTendency, '/bench/tendency_node/evaluate')
                assert client.wait_for_service(timeout_sec=30)
                rng = np.random.default_rng(0)
                obs = [observation_msg(rng.integers(0, 5 if encoding == 'mono8' else 256, size=shape,
                                                    dtype=np.uint8), encoding) for _ in range(20)]
                request = EvaluateTendency.Request(observations=obs)
                times = []
                for i in range(calls + 10):
                    t0 = time.perf_counter()
                    r = call_service(node, executor, client, request)
                    if i >= 10:  # warm-up calls not counted
                        times.append(time.perf_counter() - t0)
                    assert r.success and len(r.hints) == 20
                times.sort()
                out[label] = (statistics.median(times) * 1e3, times[int(0.9 * len(times))] * 1e3)
        finally:
            stop_process(proc)
    return out


def default_train(tmp: pathlib.Path) -> dict:
    trl = str(LIB / 'trl_tools/lib/trl_tools/trl')
    t0 = time.monotonic()
    out = subprocess.run([trl, 'train', 'maze7', '--runs', str(tmp / 'runs')], capture_output=True, text=True)
    wall = time.monotonic() - t0
    if out.returncode != 0:
        return {'error': (out.stdout + out.stderr)[-1500:]}
    [run] = list((tmp / 'runs').iterdir())
    summary = json.loads((run / 'summary.json').read_text())
    summary['launcher_wall_s'] = round(wall, 1)
    return summary


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--steps', type=int, default=12000, help='env steps of each throughput run')
    parser.add_argument('--skip-train', action='store_true', help='skip the default trl train run')
    parser.add_argument('--skip-latency', action='store_true', help='skip the tendency-service latency')
    parser.add_argument('--envs', type=int, nargs='+', default=[1], metavar='E',
                        help='environments per worker (a3c.envs_per_worker) of the throughput runs (default: 1)')
    args = parser.parse_args()
    os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    with tempfile.TemporaryDirectory(prefix='trl-bench-') as d:
        tmp = pathlib.Path(d)
        # E by E, each suite run right after the in-process run it is compared with
        rates = {e: (in_process(args.steps, e), through_suite(args.steps, tmp, 'plain', e),
                     through_suite(args.steps, tmp, 'trl', e)) for e in args.envs}
        latency = {} if args.skip_latency else tendency_latency(tmp)
        train = None if args.skip_train else default_train(tmp)
    print(f'# node suite vs in-process, A3C 2 workers, maze7 (layout seed 3), t_max 20, {args.steps} env steps each')
    print(f'# reproduce: python bench/bench_node_suite.py --steps {args.steps} --envs {" ".join(map(str, args.envs))}'
          f'{" --skip-train" if args.skip_train else ""}{" --skip-latency" if args.skip_latency else ""}')
    for e, (local, plain, full) in rates.items():
        print(f'E = {e} environments per worker (a3c.envs_per_worker; through the suite: sim_node -p envs:={e})')
        print(f'  in-process A3C                     {local:8.1f} env steps/s')
        print(f'  node suite, task starts (plain)    {plain:8.1f} env steps/s   ratio {plain / local:.2f} '
              f'(goal >= 0.5)')
        print(f'  node suite, full TRL (curriculum,  {full:8.1f} env steps/s   ratio {full / local:.2f} '
              f'(goal >= 0.7)')
        print('    tendency hints, submitted episodes)')
    if len(rates) > 1:
        e1 = args.envs[0]
        for e, (local, plain, full) in rates.items():
            print(f'  E = {e} against E = {e1}: in-process {local / rates[e1][0]:.2f} x, plain suite '
                  f'{plain / rates[e1][1]:.2f} x, full TRL suite {full / rates[e1][2]:.2f} x')
    for label, (median, p90) in latency.items():
        print(f'tendency ~/evaluate, batch of 20 {label:15s}: median {median:.2f} ms, p90 {p90:.2f} ms')
    if train is not None:
        if 'error' in train:
            print(f'default trl train maze7 FAILED: {train["error"]}')
        else:
            print(f'default trl train maze7: curriculum done in {train["wall_s"]:.0f} s '
                  f'({train["launcher_wall_s"]:.0f} s '
                  f'with start-up and evaluation), {train["env_steps"]:,} env steps, '
                  f'{100 * train["eval_success_rate"]:.0f} % success from the task start')
    return 0


if __name__ == '__main__':
    sys.exit(main())
