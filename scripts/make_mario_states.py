#!/usr/bin/env python3
"""Write trl_sim/trl_sim/models/mario/states_<level>.yaml: the start, the goal state and the keyframes of a Mario level,
from a seeded play-through search (trl_sim.mario_playthrough). Run it again when the emulator (cynes) changes:
its snapshots hold the emulator's own save format, which another build refuses.

    . env.sh && python scripts/make_mario_states.py [--level 1-1] [--seed 0] [--keyframes 4]
"""
import argparse
import pathlib
import sys
import time

from trl_common.state_files import save_states
from trl_sim.mario import Mario, states_file
from trl_sim.mario_playthrough import goal_and_keyframes, play_through


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--level', default='1-1')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--keyframes', type=int, default=4)
    parser.add_argument('--out', type=pathlib.Path, default=None, help='default: the shipped file of the level')
    args = parser.parse_args(argv)
    task = Mario(args.level, boot=True)
    t0 = time.monotonic()
    trail = play_through(task, args.seed)
    named = [('start', trail[0])] + goal_and_keyframes(task, trail, args.keyframes)
    out = args.out or states_file(task.level)
    save_states(out, named, comment=(
        f'mario {task.level}: goal and keyframes from scripts/make_mario_states.py --level {task.level} --seed '
        f'{args.seed} --keyframes {args.keyframes} ({len(trail)} safe points, {time.monotonic() - t0:.0f} s)\n'
        'x, y in tiles (16 px); snapshot: the cynes save state with trl_sim.mario\'s header'))
    for name, state in named:
        print(f'{name}: x = {state.extra_values[0]:.2f}, y = {state.extra_values[1]:.2f} tiles')
    print(f'wrote {out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
