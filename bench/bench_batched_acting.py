#!/usr/bin/env python3
"""In-process A3C env steps/s with E environments per worker (a3c.envs_per_worker), as ratios to E = 1 measured
in the same run (issue: fast learner). 2 workers, t_max 20, episodes from the task start, the App. D network of
each task: the Maze network on maze40, the MuJoCo network on grasp (64 x 64 depth). Rate = env steps between the
first and the last finished episode of a run / the wall time between them (process start-up not counted; a run
with fewer than two episodes falls back to all steps / all time, which counts the start-up).

Reproduce:  . env.sh && python bench/bench_batched_acting.py [--maze-steps 8000] [--grasp-steps 600] [--envs 1 2 4 8]
"""
import argparse
import time

from trl_learning.a3c import A3C, A3CConfig
from trl_learning.networks import encode_observation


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
    wall = time.monotonic() - t0
    if len(outcomes) >= 2 and outcomes[-1].wall_time > outcomes[0].wall_time:
        return (outcomes[-1].global_steps - outcomes[0].global_steps) / (outcomes[-1].wall_time - outcomes[0].wall_time)
    return a3c.global_steps / wall


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--maze-steps', type=int, default=8000)
    parser.add_argument('--grasp-steps', type=int, default=600)
    parser.add_argument('--envs', type=int, nargs='+', default=[1, 2, 4, 8])
    args = parser.parse_args()
    from trl_sim.maze import Maze, MazeFactory
    maze_shape = encode_observation(Maze(40).reset(), 'maze_codes').shape
    print('# in-process A3C, 2 workers, t_max 20; env steps/s by envs_per_worker E, ratio to E = 1 in this run')
    print(f'# reproduce: python bench/bench_batched_acting.py --maze-steps {args.maze_steps} '
          f'--grasp-steps {args.grasp_steps} --envs {" ".join(map(str, args.envs))}')
    for label, run, steps in (
            ('maze40 (Maze network)', lambda e, s: rate('maze', 'maze_codes', maze_shape, 4, MazeFactory(40, 1600),
                                                        s, e), args.maze_steps),
            ('grasp (MuJoCo network, depth)', lambda e, s: rate('mujoco', 'depth', (1, 64, 64), 7,
                                                                GraspFactory(300), s, e), args.grasp_steps)):
        base = None
        for e in args.envs:
            r = run(e, steps * e if e > 1 else steps)  # more steps for bigger E: each run spans several updates
            base = base or r
            print(f'{label:32s} E = {e:2d}: {r:8.1f} env steps/s   ratio {r / base:5.2f}', flush=True)


if __name__ == '__main__':
    main()
