"""`trl`: the trl-ros command line."""
import argparse
import signal
import sys


def _health(args) -> int:
    from trl_tools import health
    results = health.run_checks()
    print(health.format_report(results))
    return 0 if all(r.ok for r in results) else 1


def _bag_info(args) -> int:
    from trl_tools.bags import bag_info
    try:
        print(bag_info(args.bag).format())
    except ValueError as exc:
        print(f'trl bag info: {exc}', file=sys.stderr)
        return 1
    return 0


def _bag_record(args) -> int:
    """The recorder node in the foreground (Ctrl-C finalises the bag): this process becomes it."""
    import os
    import yaml
    from trl_tools.launch_plan import executable
    bad = [t for t in args.topics if not t.startswith('/')]
    if bad:
        print(f'trl bag record: topics must be absolute names (/ns/topic), got {bad}', file=sys.stderr)
        return 2
    recorder = executable('trl_tools', 'recorder')
    topics = yaml.safe_dump(list(args.topics), default_flow_style=True).strip()
    os.execv(recorder, [recorder, '--ros-args', '-p', f'topics:={topics}', '-p', f'output:={args.output}',
                        '-p', f'storage:={args.storage}'])


def _heatmap(args) -> int:
    from trl_tools.ros.heatmap_run import run_heatmap
    try:
        written = run_heatmap(args.run, args.grid or (), args.fix or (), args.n, args.height, args.out, args.at)
    except ValueError as exc:
        print(f'trl heatmap: {exc}', file=sys.stderr)
        return 2
    except RuntimeError as exc:  # a node that does not answer (ServiceError)
        print(f'trl heatmap: {exc}', file=sys.stderr)
        return 1
    for path in written:
        print(f'trl heatmap: wrote {path}')
    return 0


def _bag_reindex(args) -> int:
    from trl_tools.bag_reindex import reindex
    try:
        print(reindex(args.bag))
    except ValueError as exc:
        print(f'trl bag reindex: {exc}', file=sys.stderr)
        return 1
    return 0


DEFAULT_TASK = 'maze7'  # the embedded default: done in minutes on 2 cores (trl_tools/config/maze7.yaml)


def _train(args) -> int:
    from trl_tools import train
    task = args.task or (None if args.resume else DEFAULT_TASK)
    return train.train(task, args.workers, args.variant, args.record, args.resume, args.runs,
                       args.max_minutes, args.eval_episodes, args.dry_run, args.envs_per_worker,
                       args.max_env_steps, args.until, drivers=args.drivers, storage=args.record_storage,
                       demonstrations=args.demonstrations, engine=args.engine, preset=args.preset,
                       no_final_eval=args.no_final_eval)


def _experiment(args) -> int:
    from trl_tools import experiment
    return experiment.experiment(args.name, args.seeds, args.tasks, args.max_env_steps, args.variants, args.resume,
                                 args.workers, args.envs_per_worker, args.max_minutes, args.results, args.engine)


def _record(kind):
    def run(args) -> int:
        import rclpy
        from trl_tools.ros.record_state import record
        rclpy.init()
        try:
            print(record(args.namespace, args.file, kind, args.name, args.timeout))
        except (ValueError, RuntimeError) as exc:  # a driver that is not there: ServiceError (a RuntimeError)
            print(f'trl driver record-{kind}: {exc}', file=sys.stderr)
            return 1
        finally:
            rclpy.try_shutdown()
        return 0
    return run


def _driver_check(args) -> int:
    import rclpy
    from trl_tools.ros.driver_check import check_driver, format_table
    rclpy.init()
    try:
        rows = check_driver(args.namespace, args.timeout)
    finally:
        rclpy.try_shutdown()
    print(format_table(args.namespace, rows))
    return 0 if all(r.ok for r in rows) else 1


def _eval(args) -> int:
    from trl_tools import train
    return train.evaluate(args.run, args.episodes, args.task, args.engine)


def build_parser() -> argparse.ArgumentParser:
    from trl_tools import run_spec
    # not a LaunchSpec field: the policy node's a3c.envs_per_worker, its docstring read from source (importing
    # trl_learning.a3c imports torch, too slow for --help)
    from trl_common.typed_params import source_field_docs
    envs_help = (source_field_docs('trl_learning.a3c', 'A3CConfig')['envs_per_worker'] + " Sets the policy node's "
                 "a3c.envs_per_worker; each worker's sim node then hosts E (-p envs:=E). Default: the config's, "
                 "else 1.")
    parser = argparse.ArgumentParser(prog='trl', description='trl-ros: Tendency RL as a ROS 2 Jazzy node suite.')
    sub = parser.add_subparsers(dest='command', metavar='COMMAND')
    p = sub.add_parser('health', help='print a health report of the stack (ROS, trl packages, MuJoCo, torch)')
    p.set_defaults(func=_health)
    t = sub.add_parser('train', help='train a TRL agent with the node suite (sim, tendency, curriculum, policy)')
    t.add_argument('task', nargs='?', help='task config name (trl_tools/config/<task>.yaml), e.g. maze7 (the '
                   'default), maze40, grasp, or the path of a config file of your own (*.yaml)')
    run_spec.add_flags(t)  # --workers, --variant, --budget-steps, ...: LaunchSpec's fields (default: the config's)
    t.add_argument('--envs-per-worker', type=int, metavar='E', help=envs_help)
    t.add_argument('--engine', default='suite', help='suite: the ROS 2 node suite (the default; robots too); '
                   'embedded: the same run in one process tree at in-process speed, simulated tasks only '
                   '(trl_tools.embedded); a run made under one resumes under the other')
    t.add_argument('--resume', metavar='RUN', help='continue the run in this folder from its checkpoints')
    t.add_argument('--runs', default='runs', help='folder for new run folders (default: runs)')
    t.add_argument('--dry-run', action='store_true', help='write the run folder and print the node commands; '
                   'start nothing (for ros2 launch trl_tools trl_train.launch.py '
                   'params_file:=<run>/params.session.yaml); with --resume RUN: check RUN, start nothing')
    t.set_defaults(func=_train)
    x = sub.add_parser('experiment', help='run one of the paper\'s experiments (several trainings through the node '
                       'suite) and write results/<name>/: runs.csv, summary.md, figures')
    x.add_argument('name', nargs='?', help='ablation, phase-admin, keyframes, demonstrations, grasp or '
                   'mario-table (trl_tools.experiment)')
    x.add_argument('--seeds', type=int, metavar='N', help='seeds per variant (default: the experiment\'s)')
    x.add_argument('--tasks', nargs='+', metavar='TASK', help='task configs to run it on (default: the '
                   'experiment\'s; a name or a config file)')
    x.add_argument('--variants', nargs='+', metavar='V', help='only these of the experiment\'s variants')
    run_spec.add_flags(x, ('workers', 'max_env_steps', 'max_minutes'),
                       {n: "Each run's (default: the experiment's, else the task config's; with --resume: of the runs "
                        'still to make).' for n in ('workers', 'max_env_steps', 'max_minutes')})
    x.add_argument('--envs-per-worker', type=int, metavar='E', help=envs_help + " Each run's (default: the task "
                   "config's).")
    x.add_argument('--resume', metavar='RESULTS', help='go on with the experiment in this folder; finished runs '
                   'are kept')
    x.add_argument('--results', default='results', help='folder for new experiments (default: results)')
    x.add_argument('--engine', help='embedded (a new experiment\'s default: the runs at in-process speed) or suite '
                   '(every run through the node suite); a resumed experiment keeps its own unless given')
    x.set_defaults(func=_experiment)
    e = sub.add_parser('eval', help='run a trained policy from the task start and print its success rate')
    e.add_argument('run', help='the run folder of trl train')
    e.add_argument('--episodes', type=int, help='episodes (default: the run config\'s eval_episodes)')
    e.add_argument('--task', help='evaluate on this task instead of the run\'s (same observations and actions: '
                   'mario1-2 or mario1-3 for a policy trained on mario, with that level\'s completion degree); '
                   'the result goes to <run>/eval-<task>.json')
    e.add_argument('--engine', default='suite', help='suite: a policy node beside a sim node (the default); '
                   'embedded: in this process (simulated tasks only)')
    e.set_defaults(func=_eval)
    drv = sub.add_parser('driver', help='robot driver tools').add_subparsers(dest='driver_command',
                                                                             metavar='DRIVER_COMMAND', required=True)
    c = drv.add_parser('check', help='check a driver against the contract (docs/node_graph.md): a table of '
                       'pass/FAIL with the reason; exit 1 on a failure. It moves the driver')
    c.add_argument('namespace', help='the driver\'s service prefix, e.g. /trl/worker0/sim_node')
    c.add_argument('--timeout', type=float, default=10.0, help='seconds to wait for a service (default 10)')
    c.set_defaults(func=_driver_check)
    for kind, what in (('goal', 'write FILE with the driver\'s current state as the goal state'),
                       ('keyframe', 'append the driver\'s current state to the keyframe file FILE')):
        r = drv.add_parser(f'record-{kind}', help=what + ' (its ~/get_state; trl_common.state_files format)')
        r.add_argument('namespace', help='the driver\'s service prefix, e.g. /trl/worker0/sim_node')
        r.add_argument('file', help='the YAML file (goal: written; keyframe: appended to, made if missing)')
        r.add_argument('--name', default='', help=f'the entry\'s name (default: {kind}' +
                       (', then keyframe<k>' if kind == 'keyframe' else '') + ')')
        r.add_argument('--timeout', type=float, default=10.0, help='seconds to wait for the driver (default 10)')
        r.set_defaults(func=_record(kind))
    h = sub.add_parser('heatmap', help='the run\'s tendency classifier over a grid of states set on a sim node '
                       '(the paper\'s Fig. 5, 7, 13): <run>/heatmap.csv, .png, .svg')
    h.add_argument('run', help='a run folder of variant trl (its tendency.pt)')
    h.add_argument('--grid', nargs='+', metavar='NAME=LO:HI:N', help='one or two joint axes (default: every free '
                   'cell of a maze; conveyance: crane_x and crane_y over the rails)')
    h.add_argument('--fix', nargs='+', metavar='NAME=VALUE', help='joints or extras held at a value')
    h.add_argument('--n', type=int, default=25, help='points per axis of conveyance\'s default grid (default 25)')
    h.add_argument('--height', type=float, help='conveyance: crane_z of the grid (default: the task start\'s)')
    h.add_argument('--out', help='the figure\'s path (default <run>/heatmap.png; .csv and .svg beside it)')
    h.add_argument('--at', metavar='STATE', help='mario: the shipped state whose screen is mapped (start, goal or '
                   'a keyframe\'s name; default start)')
    h.set_defaults(func=_heatmap)
    bag = sub.add_parser('bag', help='rosbag2 tools').add_subparsers(dest='bag_command', metavar='BAG_COMMAND',
                                                                     required=True)
    info = bag.add_parser('info', help='print what `ros2 bag info` would: duration, messages, topics')
    info.add_argument('bag', help='the bag folder')
    info.set_defaults(func=_bag_info)
    rec = bag.add_parser('record', help='record topics to a new bag until Ctrl-C (the recorder node: the '
                         'publishers\' QoS adopted and written to metadata.yaml)')
    rec.add_argument('topics', nargs='+', metavar='TOPIC', help='absolute topic names')
    rec.add_argument('-o', '--output', required=True, help='the bag folder to create (must not exist)')
    rec.add_argument('--storage', choices=['sqlite3', 'mcap'], default='sqlite3', help='sqlite3 (default) or mcap')
    rec.set_defaults(func=_bag_record)
    reindex = bag.add_parser('reindex', help='rebuild metadata.yaml from the storage file (as `ros2 bag reindex`), '
                             'e.g. after the recorder was killed')
    reindex.add_argument('bag', help='the bag folder')
    reindex.set_defaults(func=_bag_reindex)
    return parser


def main(args=None) -> int:
    # Ctrl-C (or kill -INT) stops every command cleanly, also when this process was started from a script's
    # background job, which hands it SIGINT ignored (Python then installs no KeyboardInterrupt handler).
    signal.signal(signal.SIGINT, signal.default_int_handler)
    parser = build_parser()
    ns = parser.parse_args(args)
    if not getattr(ns, 'func', None):
        parser.print_help()
        return 2
    return ns.func(ns)


if __name__ == '__main__':
    sys.exit(main())
