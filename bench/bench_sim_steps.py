#!/usr/bin/env python3
"""Steps per second of a trl_sim task in-process vs through sim_node's step service from another process.

In-process: Task.step (which builds the observation). Through ROS: trl_msgs/Step calls to a sim_node in its own
process, with the fast call_async + spin_once pattern, observation image in every response. Measured one after
the other in the same run; the ratio is what counts on a shared machine.

Reproduce:  . env.sh && python bench/bench_sim_steps.py [--task maze40|conveyance|mario] [--seconds 3]
Issue goals: >= 2,000 steps/s in-process on one core for every MuJoCo task at 64 x 64 (step + render); through
ROS >= 0.5 x in-process for the Maze.
"""
import argparse
import os
import pathlib
import subprocess
import sys
import time

REPO = pathlib.Path(__file__).resolve().parents[1]


def in_process(task_name: str, seconds: float) -> float:
    import numpy as np
    from trl_sim.tasks import make_task
    task, rng = make_task(task_name), np.random.default_rng(0)
    task.reset()
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for a in rng.integers(task.action_spec.num_actions, size=100):
            step = task.step(int(a))
            if step.truncated or step.terminated:
                task.reset()
        n += 100
    return n / (time.perf_counter() - t0)


def through_ros(task_name: str, seconds: float) -> float:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from trl_msgs.msg import Action
    from trl_msgs.srv import Reset, Step
    env = dict(os.environ, ROS_DOMAIN_ID=os.environ.get('ROS_DOMAIN_ID', str(150 + os.getpid() % 50)),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    os.environ.update(ROS_DOMAIN_ID=env['ROS_DOMAIN_ID'], ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    sim = subprocess.Popen([str(REPO / 'ros2_ws/install/trl_sim/lib/trl_sim/sim_node'), '--ros-args', '-p',
                            f'task:={task_name}', '-r', '__ns:=/bench'], env=env, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL)
    rclpy.init()
    try:
        node = rclpy.create_node('bench_client')
        ex = SingleThreadedExecutor()
        ex.add_node(node)
        step_cli = node.create_client(Step, '/bench/sim_node/step')
        reset_cli = node.create_client(Reset, '/bench/sim_node/reset')
        if not step_cli.wait_for_service(timeout_sec=30):
            raise RuntimeError('sim_node did not come up')

        def call(client, req):
            f = client.call_async(req)
            while not f.done():
                ex.spin_once(timeout_sec=0.1)
            return f.result()
        call(reset_cli, Reset.Request())
        import numpy as np
        from trl_sim.tasks import make_task
        num_actions = make_task(task_name).action_spec.num_actions
        rng, n, t0 = np.random.default_rng(0), 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            r = call(step_cli, Step.Request(action=Action(discrete=int(rng.integers(num_actions)))))
            if r.truncated or r.terminated:
                call(reset_cli, Reset.Request())
            n += 1
        return n / (time.perf_counter() - t0)
    finally:
        rclpy.shutdown()
        sim.terminate()
        try:
            sim.wait(10)
        except subprocess.TimeoutExpired:  # never leave a node behind
            sim.kill()
            sim.wait()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--task', default='maze40')
    parser.add_argument('--seconds', type=float, default=3.0)
    args = parser.parse_args()
    local = in_process(args.task, args.seconds)
    ros = through_ros(args.task, args.seconds)
    print(f'# {args.task}: steps/s in-process vs through sim_node (other process, call_async + spin_once)')
    print(f'# reproduce: python bench/bench_sim_steps.py --task {args.task} --seconds {args.seconds}')
    print(f'in-process       {local:10.0f} steps/s')
    print(f'through sim_node {ros:10.0f} steps/s')
    print(f'ratio ROS / in-process: {ros / local:.3f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
