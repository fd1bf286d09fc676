#!/usr/bin/env python3
"""MuJoCo step + render per core at each task's observation size: today's path (one task, its own
mujoco.Renderer, Mesa llvmpipe with its default rasterizer threads: E = 1) vs trl_sim.task_batch.TaskBatch with
E = 2, 4, 8, 16 tasks whose views are drawn in one GL context, in exact mode (each view read back alone:
observations bit for bit the task's own) and one-read mode (all views in one framebuffer, one read-back: within a
rounding step); each also with LP_NUM_THREADS=0 (llvmpipe rasterizes on the calling thread: no hand-off to its
worker threads per frame). Random actions, reset at episode end. Two figures per row: steps per wall second and
steps per CPU second of the process (all its threads: what "per core" costs). Every figure is also a ratio to
today's path measured in the same run (before and after the others, mean of the two: the machine is shared).
Each llvmpipe setting runs in its own child process (the variable is read when GL starts).

Reproduce:  . env.sh && python bench/bench_mujoco_batch.py [--tasks grasp conveyance pick_and_place]
            [--envs 2 4 8 16] [--seconds 0.5]
Issue #12 goal: >= 2,000 steps/s per core with E environments (758-1,333 today).
"""
import argparse
import json
import os
import subprocess
import sys
import time


def today(name: str, seconds: float) -> float:
    import numpy as np
    from trl_sim.tasks import make_task
    task, rng = make_task(name, seed=0), np.random.default_rng(0)
    n, t0, c0 = 0, time.perf_counter(), time.process_time()
    while time.perf_counter() - t0 < seconds:
        step = task.step(int(rng.integers(task.action_spec.num_actions)))
        if step.terminated or step.truncated:
            task.reset()
        n += 1
    return n / (time.perf_counter() - t0), n / (time.process_time() - c0)


def batched(name: str, envs: int, seconds: float, one_read: bool):
    import numpy as np
    from trl_sim.task_batch import TaskBatch
    from trl_sim.tasks import make_task
    batch = TaskBatch([make_task(name, seed=i) for i in range(envs)], one_read=one_read)
    rng, num = np.random.default_rng(0), batch.tasks[0].action_spec.num_actions
    n, t0, c0 = 0, time.perf_counter(), time.process_time()
    while time.perf_counter() - t0 < seconds:
        for lane, step in zip(batch.lanes, batch.step_all([int(a) for a in rng.integers(num, size=envs)])):
            if step.terminated or step.truncated:
                lane.reset()
        n += envs
    wall, cpu = n / (time.perf_counter() - t0), n / (time.process_time() - c0)
    summary = batch.profile_summary()
    batch.close()
    return wall, cpu, summary


def child(tasks, envs, seconds):
    out = {}
    for name in tasks:
        before = today(name, seconds)
        rows = [[e, *batched(name, e, seconds, False), *batched(name, e, seconds, True)] for e in envs]
        after = today(name, seconds)
        out[name] = {'today': [(x + y) / 2 for x, y in zip(before, after)], 'rows': rows}
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    p.add_argument('--tasks', nargs='+', default=['grasp', 'conveyance', 'pick_and_place'])
    p.add_argument('--envs', nargs='+', type=int, default=[2, 4, 8, 16])
    p.add_argument('--seconds', type=float, default=0.5)
    p.add_argument('--child', action='store_true', help=argparse.SUPPRESS)
    a = p.parse_args()
    if a.child:
        print(json.dumps(child(a.tasks, a.envs, a.seconds)))
        return
    args = [sys.executable, __file__, '--child', '--tasks', *a.tasks, '--envs', *map(str, a.envs), '--seconds',
            str(a.seconds)]
    env = {k: v for k, v in os.environ.items() if k != 'LP_NUM_THREADS'}
    runs = {'llvmpipe default threads': json.loads(subprocess.check_output(args, env=env)),
            'LP_NUM_THREADS=0': json.loads(subprocess.check_output(args, env=dict(env, LP_NUM_THREADS='0')))}
    print(f'reproduce: . env.sh && python bench/bench_mujoco_batch.py --tasks {" ".join(a.tasks)} --envs '
          f'{" ".join(map(str, a.envs))} --seconds {a.seconds}   (MUJOCO_GL={os.environ.get("MUJOCO_GL")}, '
          f'{os.cpu_count()} CPUs)')
    print('steps/s: wall | per CPU second; x = ratio to today (E = 1, own Renderer, default threads) in this run')
    for name in a.tasks:
        base_wall, base_cpu = runs['llvmpipe default threads'][name]['today']
        print(f'{name}: today {base_wall:.0f} | {base_cpu:.0f} steps/s')
        for setting, result in runs.items():
            wall, cpu = result[name]['today']
            print(f'  {setting}: E =  1 own Renderer {wall:5.0f} | {cpu:5.0f} = {wall / base_wall:.2f} x | '
                  f'{cpu / base_cpu:.2f} x')
            for e, ew, ec, _, ow, oc, summary in result[name]['rows']:
                print(f'  {setting}: E = {e:2d} exact {ew:5.0f} | {ec:5.0f} = {ew / base_wall:.2f} x | '
                      f'{ec / base_cpu:.2f} x   one-read {ow:5.0f} | {oc:5.0f} = {ow / base_wall:.2f} x | '
                      f'{oc / base_cpu:.2f} x')
            print(f'    profile ({setting}, one-read E = {result[name]["rows"][-1][0]}): '
                  f'{result[name]["rows"][-1][-1]}')


if __name__ == '__main__':
    main()
