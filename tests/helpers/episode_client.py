"""One client of a sim node, run as its own OS process by tests/test_multi_client_loss.py.

    python tests/helpers/episode_client.py --sim /loss/sim_node --seconds 20 --client 0

Runs episodes through the project's own client (trl_learning.ros.workers: WorkerLink + SimServiceEnv: retries with
request ids) for `--seconds`: a reset, then random steps until terminated or truncated. Several clients on one sim node
interleave their steps (one task state): that is fine here, the test is about the service losing replies
(ros2/rmw#372), not the episodes' meaning. Protocol on stdout: `ready` once the service answered, then it waits
for a line on stdin (the test's barrier, so all clients run at once), then one JSON line at the end:
{"client", "calls", "retries", "episodes", "failed", "errors", "seconds"}. An episode that raised is failed.
"""
import argparse
import json
import random
import sys
import time


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--sim', required=True, help='the sim node, fully qualified (e.g. /loss/sim_node)')
    parser.add_argument('--seconds', type=float, default=20.0)
    parser.add_argument('--client', type=int, default=0)
    parser.add_argument('--timeout', type=float, default=10.0, help='a call with no answer after this long fails')
    args = parser.parse_args(argv)

    from trl_msgs.srv import GetState
    from trl_learning.ros.workers import Endpoints, SimServiceEnv, WorkerLink
    link = WorkerLink(args.client, Endpoints(sim_node_format=args.sim, curriculum='', tendency='',
                                             timeout_s=args.timeout), node_name=f'episode_client{args.client}')
    calls = episodes = failed = 0
    errors, elapsed = [], 0.0
    try:
        env = SimServiceEnv(link)
        link.call(GetState, f'{args.sim}/get_state', GetState.Request())  # waits for the node to be up
        print('ready', flush=True)
        sys.stdin.readline()  # the barrier: every client is ready
        rng = random.Random(args.client)
        started = time.monotonic()
        end = started + args.seconds
        while time.monotonic() < end:
            episodes += 1
            try:
                env.reset_to(None)
                calls += 1
                while True:
                    step = env.step(rng.randrange(4))
                    calls += 1
                    if step.terminated or step.truncated or time.monotonic() >= end:
                        break
            except Exception as exc:  # a lost reply that the retry did not recover, or a refusal
                failed += 1
                if len(errors) < 5:
                    errors.append(f'{type(exc).__name__}: {exc}'[:300])
        elapsed = time.monotonic() - started
    finally:
        link.close()
    print(json.dumps({'client': args.client, 'calls': calls, 'retries': link.retries, 'episodes': episodes,
                      'failed': failed, 'errors': errors, 'seconds': round(elapsed, 2)}), flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
