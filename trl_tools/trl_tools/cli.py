"""`trl`: the trl-ros command line."""
import argparse
import sys


def _health(args) -> int:
    from trl_tools import health
    results = health.run_checks()
    print(health.format_report(results))
    return 0 if all(r.ok for r in results) else 1


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='trl', description='trl-ros: Tendency RL as a ROS 2 Jazzy node suite.')
    sub = parser.add_subparsers(dest='command', metavar='COMMAND')
    p = sub.add_parser('health', help='print a health report of the stack (ROS, trl packages, MuJoCo, torch)')
    p.set_defaults(func=_health)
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
