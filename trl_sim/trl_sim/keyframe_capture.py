"""Write a task's keyframes.yaml from a run of its scripted solver: the states where the solver's action first
changes to each of the given actions (None: the first step; 'end': the state the solver finishes in), named;
or, for a plan ('evenly', n), n states evenly spaced over the solver's run. Real states, so every shipped keyframe
is physically valid.

    python -m trl_sim.keyframe_capture grasp       (rewrites models/grasp/keyframes.yaml)
"""
import sys

import yaml

from trl_sim.keyframe_files import keyframes_path

PLANS = {
    # task: (seed, extras forced before the run, [(action, name), ...] in the order they occur)
    'conveyance': (0, {'green_basket': 0.0}, [(5, 'above the ball'), (7, 'fingers around the ball'),
                                              (4, 'ball lifted'), (0, 'carrying to the green basket'),
                                              (6, 'over the green basket')]),
    'grasp': (0, {}, [(None, 'start above the plane'), (5, 'above the cube'), (6, 'fingers around the cube'),
                      (4, 'lifting'), ('end', 'cube lifted')]),
    'pick_and_place': (0, {}, ('evenly', 14)),
}


def capture(task_name: str):
    from trl_sim.tasks import make_task
    seed, forced, plan = PLANS[task_name]
    task = make_task(task_name)
    module = sys.modules[type(task).__module__]
    task.reset(seed)
    state = task.get_state()
    for name, value in forced.items():
        state.extra_values[state.extra_names.index(name)] = value
    task.set_state(state)
    out, prev = [], 'none yet'

    def snap(name):
        s = task.get_state()
        extras = {k: round(v, 4) for k, v in zip(s.extra_names, s.extra_values) if k != 'steps'}
        out.append({'name': name, 'joints': {n: round(v, 4) for n, v in zip(s.joint_names, s.joint_positions)},
                    'objects': {n: [round(v, 4) for v in p] for n, p in zip(s.object_names, s.object_poses)},
                    'extras': extras})
    if plan[0] == 'evenly':
        start = task.get_state()
        steps = len(module.solve(task))
        task.set_state(start)
        marks = {round(i * (steps - 1) / (plan[1] - 1)) for i in range(plan[1])}
        for i in range(steps):
            if i in marks:
                snap(f'step {i} of {steps}')
            task.step(module.scripted_action(task))
        return task, out
    wanted = list(plan)
    for _ in range(task.max_steps):
        action = module.scripted_action(task)
        if wanted and ((wanted[0][0] is None and prev == 'none yet') or
                       (action != prev and action == wanted[0][0])):
            snap(wanted.pop(0)[1])
        prev = action
        if task.step(action).terminated:
            break
    if wanted and wanted[0][0] == 'end':
        snap(wanted.pop(0)[1])
    if wanted:
        raise RuntimeError(f'{task_name}: the solver never reached {[n for _, n in wanted]}')
    return task, out


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1 or argv[0] not in PLANS:
        print(f'usage: python -m trl_sim.keyframe_capture {{{",".join(PLANS)}}}', file=sys.stderr)
        return 2
    task, frames = capture(argv[0])
    header = (f'# {len(frames)} rough key states of the {argv[0]} task, captured from its scripted solver by\n'
              f'# `python -m trl_sim.keyframe_capture {argv[0]}` and rounded. Checked by trl_sim.keyframe_files.\n')
    keyframes_path(task.scene).write_text(header + yaml.safe_dump(frames, sort_keys=False))
    print(f'wrote {len(frames)} keyframes to {keyframes_path(task.scene)}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
