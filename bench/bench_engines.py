#!/usr/bin/env python3
"""Env steps/s of one TRL run under each engine, as ratios to bare in-process A3C measured in the same run (issue
"One run, two engines").

- bare: A3C.train alone (trl_learning.a3c), 2 workers x E environments from the task start, the task's App. D
  network; no curriculum, no hints, no tendency, no files;
- embedded plain A3C: `trl train CONFIG --engine embedded --variant plain_a3c`, bare's episodes (from the task
  start) with the engine's machinery (tickets over pipes, metrics.csv, checkpoints): what the engine itself costs;
- embedded: `trl train CONFIG --engine embedded`, the full TRL loop (curriculum, hints, tendency updates, Alg. 2's
  measurements, checkpoints, metrics.csv), 2 workers x E, with the task-start evaluation off (eval_every_steps 0:
  its episodes are not training steps, so they would count against either engine alike);
- suite (--suite): the same config through the node suite (`--engine suite`), once per --hint-sources (the policy
  node's hint_source: 'weights', hints computed in the workers from the tendency node's ~/weights, or
  'evaluate', one ~/evaluate call per rollout).
CONFIG is the shipped task config with those two changes, written to a temporary folder. A run's rate is env steps
between its first and its last finished episode / the wall time between them (metrics.csv's wall_time and
env_steps; start-up not counted); bare's, the same from A3C.train's outcomes.

Goals (issue 27): embedded full TRL >= 0.8 x bare; suite >= 0.4 x embedded.

Reproduce:  . env.sh && python bench/bench_engines.py [--task maze40] [--envs 8] [--steps 120000] [--suite]
"""
import argparse
import csv
import pathlib
import subprocess
import sys
import tempfile
import time

import yaml

REPO = pathlib.Path(__file__).resolve().parents[1]


def bare_rate(task: str, envs: int, steps: int) -> float:
    from trl_learning.a3c import A3C
    from trl_learning.networks import encode_observation
    from trl_tools.embedded import LocalEnv, make_tasks, read_configs
    from trl_tools.launch_plan import resolve, session_config, task_config
    cfg = session_config(resolve(task_config(task), pathlib.Path('.')), pathlib.Path('.'))
    configs = read_configs(cfg, make_tasks(_sim(cfg))[0].spec(), 'plain_a3c')
    a3c_config = configs.a3c
    a3c_config.envs_per_worker = envs
    env = LocalEnv(make_tasks(configs.sim)[0])
    shape = encode_observation(env.reset_to(None), a3c_config.observation_encoding).shape
    a3c = A3C(a3c_config, shape, configs.policy.num_actions)
    t0 = time.monotonic()
    outcomes = a3c.train(TaskFactory(configs.sim), steps, timeout_s=3600)
    end, wall = time.time(), time.monotonic() - t0
    if outcomes and end - outcomes[0].wall_time > 0.2 * wall:
        return (a3c.global_steps - outcomes[0].global_steps) / (end - outcomes[0].wall_time)
    return a3c.global_steps / wall


def _sim(cfg):
    from trl_sim.sim_config import SimNodeConfig
    from trl_common.typed_params import from_params
    return from_params(SimNodeConfig, cfg.params('sim_node'))


class TaskFactory:
    """Lane k's task, as a sim node with the config's parameters makes it (picklable)."""

    def __init__(self, sim):
        self.sim = sim

    def __call__(self, lane: int):
        from trl_tools.embedded import make_tasks
        return make_tasks(self.sim)[0]


def bench_config(task: str, envs: int, steps: int, folder: pathlib.Path, hint_source: str = 'weights') -> pathlib.Path:
    """The shipped config with the evaluation off, E environments per worker, a step budget and a hint source."""
    from trl_tools.launch_plan import config_dir
    data = yaml.safe_load((config_dir() / f'{task}.yaml').read_text())
    data['trl_train'].update(max_env_steps=steps, max_minutes=60.0)
    policy = data.setdefault('/**/policy_node', {'ros__parameters': {}})['ros__parameters']
    policy['eval_every_steps'] = 0
    policy['hint_source'] = hint_source
    policy.setdefault('a3c', {})['envs_per_worker'] = envs
    path = folder / f'{task}-bench-{hint_source}.yaml'
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def run_rate(engine: str, config: pathlib.Path, runs: pathlib.Path, variant: str = 'trl') -> float:
    """Train the config under `engine`; the rate from its metrics.csv."""
    out = subprocess.run([str(REPO / 'trl'), 'train', str(config), '--engine', engine, '--runs', str(runs),
                          '--eval-episodes', '1', '--variant', variant], capture_output=True, text=True, cwd=REPO)
    folders = sorted(runs.iterdir(), key=lambda p: p.stat().st_mtime)
    if not folders:
        sys.exit(f'{engine}: no run folder; its output:\n{out.stdout[-2000:]}\n{out.stderr[-2000:]}')
    with open(folders[-1] / 'metrics.csv') as f:
        rows = list(csv.DictReader(f))
    if len(rows) < 2:
        sys.exit(f'{engine}: {len(rows)} episodes in metrics.csv; its output:\n{out.stdout[-2000:]}')
    first, last = rows[0], rows[-1]
    return (float(last['env_steps']) - float(first['env_steps'])) / (float(last['wall_time']) -
                                                                     float(first['wall_time']))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--task', default='maze40')
    parser.add_argument('--envs', type=int, nargs='+', default=[8])
    parser.add_argument('--steps', type=int, default=120000, help='env steps of each run')
    parser.add_argument('--suite', action='store_true', help='also the node suite')
    parser.add_argument('--hint-sources', nargs='+', default=['weights'], choices=['weights', 'evaluate'],
                        help='the suite runs\' hint_source (one run each)')
    parser.add_argument('--skip-bare', action='store_true', help='no bare and no embedded runs (the suite only)')
    args = parser.parse_args()
    print(f'# env steps/s of {args.task}, 2 workers x E environments; ratios within this run')
    print(f'# reproduce: python bench/bench_engines.py --task {args.task} --envs {" ".join(map(str, args.envs))} '
          f'--steps {args.steps}{" --suite" if args.suite else ""} --hint-sources {" ".join(args.hint_sources)}'
          f'{" --skip-bare" if args.skip_bare else ""}')
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        for e in args.envs:
            config = bench_config(args.task, e, args.steps, tmp)
            line, embedded = f'E = {e:2d}:', None
            if not args.skip_bare:
                bare = bare_rate(args.task, e, args.steps)
                runs = tmp / f'embedded-plain-{e}'
                runs.mkdir()
                plain = run_rate('embedded', config, runs, 'plain_a3c')
                runs = tmp / f'embedded-{e}'
                runs.mkdir()
                embedded = run_rate('embedded', config, runs)
                line += (f' bare A3C {bare:7.0f} | embedded plain A3C {plain:7.0f} ({plain / bare:.2f} x bare) | '
                         f'embedded full TRL {embedded:7.0f} ({embedded / bare:.2f} x bare, goal >= 0.8)')
            for source in (args.hint_sources if args.suite else []):
                runs = tmp / f'suite-{e}-{source}'
                runs.mkdir()
                suite = run_rate('suite', bench_config(args.task, e, args.steps, tmp, source), runs)
                line += f' | suite full TRL, hints {source} {suite:7.0f}'
                if embedded:
                    line += f' ({suite / embedded:.2f} x embedded, goal >= 0.4)'
            print(line, flush=True)


if __name__ == '__main__':
    main()
