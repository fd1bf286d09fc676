#!/usr/bin/env python3
"""In-process A3C env steps/s with E environments per worker (a3c.envs_per_worker), as ratios to E = 1 measured
in the same run (issue: fast learner), and where a step's time goes.

Rates: 2 workers (processes), t_max 20, episodes from the task start, the App. D network of each task: the Maze
network on maze40, the MuJoCo network on grasp (64 x 64 depth). Rate = env steps from the first finished episode
to the end of the run / the wall time between them (process start-up not counted; a run whose first episode ends
in its last fifth falls back to all steps / all time, which counts the start-up).

Profile (--profile E): one worker in this process, E lanes, for --profile-seconds per task, its time split into
env (Task.step: simulation and rendering in-process), acting forward passes, the worker's own bookkeeping
(encoding, sampling, recording), rewards (shaping; no hints here) and update (the replay through the network,
backward, clipping, the shared Adam step), each as a share of the wall time and in microseconds per env step.

Reproduce:  . env.sh && python bench/bench_batched_acting.py [--maze-steps 8000] [--grasp-steps 600]
                [--maze-envs 1 8 16 32 64] [--grasp-envs 1 4 8 16] [--profile 16] [--profile-seconds 10]
"""
import argparse
import collections
import time

import torch

from trl_learning.a3c import A3C, A3CConfig, BatchedWorker, SharedAdam, Worker
from trl_learning.networks import build_network, encode_observation


class GraspFactory:
    """grasp tasks for the workers' lanes (picklable; MuJoCo imported in the worker)."""

    def __init__(self, max_steps: int):
        self.max_steps = max_steps

    def __call__(self, lane_id: int):
        from trl_sim.tasks import make_task
        return make_task('grasp', seed=lane_id, max_steps=self.max_steps)


def rate(network, encoding, shape, actions, factory, steps, envs):
    a3c = A3C(A3CConfig(workers=2, envs_per_worker=envs, t_max=20, network=network, observation_encoding=encoding,
                        seed=0), shape, actions)
    t0 = time.monotonic()
    outcomes = a3c.train(factory, steps, timeout_s=3600)
    end, wall = time.time(), time.monotonic() - t0
    if outcomes and end - outcomes[0].wall_time > 0.2 * wall:
        return (a3c.global_steps - outcomes[0].global_steps) / (end - outcomes[0].wall_time)
    return a3c.global_steps / wall


class Timed:
    """Adds the wall time of calls to `method` of `target` to `clock[key]`."""

    def __init__(self, clock, key, target, method):
        inner = getattr(target, method)

        def timed(*args, **kwargs):
            t = time.perf_counter()
            try:
                return inner(*args, **kwargs)
            finally:
                clock[key] += time.perf_counter() - t
        setattr(target, method, timed)


def profile(network, encoding, shape, actions, factory, envs, seconds):
    """One worker with `envs` lanes in this process: where its time goes."""
    torch.set_num_threads(1)
    config = A3CConfig(workers=1, envs_per_worker=envs, t_max=20, network=network, observation_encoding=encoding)
    shared = build_network(network, shape, actions)
    optimizer = SharedAdam(shared.parameters(), lr=config.learning_rate)
    lanes = [Worker(k, config, shared, optimizer, factory(k)) for k in range(envs)]
    worker = lanes[0] if envs == 1 else BatchedWorker(lanes)
    worker.run_update()  # warm-up
    clock = collections.Counter()
    for lane in lanes:
        Timed(clock, 'env', lane.env, 'step')
        Timed(clock, 'rewards', lane, 'rewards')
    Timed(clock, 'forward', worker.local, 'forward')
    Timed(clock, 'rollouts', worker, 'rollouts' if envs > 1 else 'rollout')
    steps0, t0 = worker.total_steps, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        worker.run_update()
    wall, steps = time.perf_counter() - t0, worker.total_steps - steps0
    parts = {'env (sim + render)': clock['env'], 'acting forward': clock['forward'],
             'worker bookkeeping': clock['rollouts'] - clock['env'] - clock['forward'],
             'rewards': clock['rewards'],
             'update (replay, backward, Adam)': wall - clock['rollouts'] - clock['rewards']}
    print(f'#   profile, 1 worker, E = {envs}: {steps / wall:.1f} env steps/s in this process')
    for name, t in parts.items():
        print(f'#     {name:34s} {100 * t / wall:5.1f} %   {1e6 * t / steps:8.1f} us / env step')


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--maze-steps', type=int, default=8000)
    parser.add_argument('--grasp-steps', type=int, default=600)
    parser.add_argument('--maze-envs', type=int, nargs='+', default=[1, 8, 16, 32, 64])
    parser.add_argument('--grasp-envs', type=int, nargs='+', default=[1, 4, 8, 16])
    parser.add_argument('--profile', type=int, default=16, help='E of the profile; 0 = no profile')
    parser.add_argument('--profile-seconds', type=float, default=10.0)
    args = parser.parse_args()
    from trl_sim.maze import Maze, MazeFactory
    maze_shape = encode_observation(Maze(40).reset(), 'maze_codes').shape
    print('# in-process A3C, 2 workers, t_max 20; env steps/s by envs_per_worker E, ratio to E = 1 in this run')
    print(f'# reproduce: python bench/bench_batched_acting.py --maze-steps {args.maze_steps} '
          f'--grasp-steps {args.grasp_steps} --maze-envs {" ".join(map(str, args.maze_envs))} '
          f'--grasp-envs {" ".join(map(str, args.grasp_envs))} --profile {args.profile} '
          f'--profile-seconds {args.profile_seconds:g}')
    tasks = (('maze40 (Maze network)', ('maze', 'maze_codes', maze_shape, 4, MazeFactory(40, 1600)),
              args.maze_steps, args.maze_envs),
             ('grasp (MuJoCo network, depth)', ('mujoco', 'depth', (1, 64, 64), 7, GraspFactory(300)),
              args.grasp_steps, args.grasp_envs))
    for label, task, steps, envs in tasks:
        base = None
        for e in envs:
            r = rate(*task, steps * e if e > 1 else steps, e)  # more steps for bigger E: each run spans updates
            base = base or r
            print(f'{label:32s} E = {e:2d}: {r:8.1f} env steps/s   ratio {r / base:5.2f}', flush=True)
        if args.profile:
            profile(*task, args.profile, args.profile_seconds)


if __name__ == '__main__':
    main()
