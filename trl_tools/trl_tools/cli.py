"""`trl`: the trl-ros command line."""
import argparse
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


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='trl', description='trl-ros: Tendency RL as a ROS 2 Jazzy node suite.')
    sub = parser.add_subparsers(dest='command', metavar='COMMAND')
    p = sub.add_parser('health', help='print a health report of the stack (ROS, trl packages, MuJoCo, torch)')
    p.set_defaults(func=_health)
    bag = sub.add_parser('bag', help='rosbag2 tools').add_subparsers(dest='bag_command', metavar='BAG_COMMAND',
                                                                     required=True)
    info = bag.add_parser('info', help='print what `ros2 bag info` would: duration, messages, topics')
    info.add_argument('bag', help='the bag folder')
    info.set_defaults(func=_bag_info)
    return parser


def main(args=None) -> int:
    parser = build_parser()
    ns = parser.parse_args(args)
    if not getattr(ns, 'func', None):
        parser.print_help()
        return 2
    return ns.func(ns)


if __name__ == '__main__':
    sys.exit(main())
