#!/usr/bin/env python3
"""What is left of a maze run's policy network: its LSTM's gates and its features, on views it can meet.

For each run folder given (a `trl train` run on a maze task, with its policy.pt), replays 64 uniform random walks
of 50 steps from random free cells of the run's maze through the checkpoint's network and prints:
- the LSTM's gates (mean of the input, forget and output gates, and the share saturated: below 0.05 or above
  0.95; for the output gate the share below 0.05, a unit whose output is shut);
- the features: the std across views of the LSTM's output h and of the FC layer's, the share of FC units
  alive (positive on some view), and the policy's mean entropy against ln(actions).
A policy that went uniform (bench/policy_collapse.py) shows here how: shut output gates (h ~ 0 on every view),
dead FC units, or features that no longer vary. docs/results.md has what it showed on maze40 (2026-12-25).
policy.pt is not committed (git-ignored, ~15 MB a run): this reads the runs of the machine that made them.

Reproduce:  . env.sh && python bench/policy_saturation.py results/maze40-none-long/maze40-2*
No goal number: a measurement of runs already made.
"""
import argparse
import math
import pathlib

import numpy as np
import torch

WALKS, STEPS = 64, 50


def walk_inputs(maze, rng: np.random.Generator, encoding: str) -> torch.Tensor:
    """(STEPS, WALKS, C, H, W): uniform random walks from random free cells, encoded for the network."""
    from trl_learning.networks import encode_observations
    from trl_sim.maze import FREE
    free = np.argwhere(maze.grid == FREE)
    walks = []
    for _ in range(WALKS):
        r, c = free[rng.integers(len(free))]
        maze.pos, maze.steps = (int(r), int(c)), 0
        frames = [maze.observe()] + [maze.step(int(rng.integers(4))).observation for _ in range(STEPS - 1)]
        walks.append(encode_observations(frames, encoding))
    return torch.tensor(np.stack(walks, 1))


def gate_stats(model, x: torch.Tensor) -> dict:
    """The gates, h, the FC features and the policy's entropy over the walks (a plain LSTM cell's gates)."""
    steps, walks = x.shape[:2]
    cell = model.lstm
    with torch.no_grad():
        features = model.convs(x.reshape(steps * walks, *x.shape[2:])).reshape(steps, walks, -1)
        h, c = model.initial_state(walks)
        gates, hs = [], []
        for t in range(steps):
            if hasattr(cell, 'weight_ih'):
                pre = features[t] @ cell.weight_ih.T + cell.bias_ih + h @ cell.weight_hh.T + cell.bias_hh
            else:  # NormLSTMCell (a3c.lstm_layer_norm)
                pre = cell.norm_ih(cell.ih(features[t])) + cell.norm_hh(cell.hh(h))
            gates.append(torch.sigmoid(pre))
            h, c = cell(features[t], (h, c))
            hs.append(h)
        g = torch.stack(gates)
        i, f, _, o = g.chunk(4, -1)
        hs = torch.stack(hs).reshape(steps * walks, -1)
        fc = model.fc(hs)
        log_p = torch.log_softmax(model.actor(fc), -1)
        entropy = float(-(log_p.exp() * log_p).sum(-1).mean())

    def saturated(v):
        return float(((v < 0.05) | (v > 0.95)).float().mean())
    return {'input': (float(i.mean()), saturated(i)), 'forget': (float(f.mean()), saturated(f)),
            'output': (float(o.mean()), saturated(o)), 'output_shut': float((o < 0.05).float().mean()),
            'h_std': float(hs.std(0).mean()), 'fc_std': float(fc.std(0).mean()),
            'fc_alive': float((fc > 0).any(0).float().mean()), 'entropy': entropy,
            'uniform': math.log(model.num_actions)}


def network_of(run_dir: pathlib.Path):
    """The run's maze and its policy network with policy.pt's weights."""
    from trl_learning.a3c import A3CConfig
    from trl_learning.networks import build_network
    from trl_sim.maze import make_maze
    from trl_sim.sim_config import SimNodeConfig
    from trl_tools import launch_plan
    spec = launch_plan.read_run_config(run_dir)
    sim = spec.typed(SimNodeConfig, 'sim_node')
    if not sim.task.startswith('maze'):
        raise ValueError(f'{run_dir}: task {sim.task}, not a maze')
    maze = make_maze(int(sim.task[4:]), seed=None if sim.seed < 0 else sim.seed)
    a3c = spec.typed(A3CConfig, 'policy_node', 'a3c')
    payload = torch.load(run_dir / 'policy.pt', weights_only=True)
    net = payload['network']
    model = build_network(net['preset'], net['input_shape'], net['num_actions'], bool(net.get('curiosity')),
                          bool(net.get('lstm_layer_norm')))
    model.load_state_dict(payload['model'])
    return maze, model.eval(), a3c.observation_encoding


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('runs', nargs='+', type=pathlib.Path, help='run folders (with policy.pt)')
    parser.add_argument('--seed', type=int, default=0, help='seed of the walks (default 0)')
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    print('run | gates: input / forget / output mean (saturated) | output gates shut | h std | FC std | FC alive '
          '| entropy (uniform)')
    for run in args.runs:
        if not (run / 'policy.pt').is_file():  # checkpoints are not committed: only a run made here has one
            print(f'{run} | no policy.pt')
            continue
        maze, model, encoding = network_of(run)
        s = gate_stats(model, walk_inputs(maze, np.random.default_rng(args.seed), encoding))
        gates = ' / '.join(f'{s[k][0]:.2f} ({s[k][1]:.2f})' for k in ('input', 'forget', 'output'))
        print(f'{run} | {gates} | {s["output_shut"]:.2f} | {s["h_std"]:.4f} | {s["fc_std"]:.4f} | '
              f'{s["fc_alive"]:.2f} | {s["entropy"]:.3f} ({s["uniform"]:.3f})')
    print(f'reproduce: python bench/policy_saturation.py {" ".join(str(r) for r in args.runs)}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
