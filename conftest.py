"""Test-wide settings, for every test under this repository (tests/ and each package's test/).

Tests that start ROS nodes must never hear another test run on the same machine: each pytest process gets
its own ROS_DOMAIN_ID and local-only discovery, before anything imports rclpy, and child processes inherit them.
"""
import os

import pytest

# Domain ids 1..100 are safe with Fast DDS's default port mapping; pick one from the pid unless the caller
# set TRL_TEST_DOMAIN_ID on purpose. Under pytest-xdist (`./trl test` runs 2 workers) the workers of one run get
# neighbouring ids from the run's shared id, so they never hear each other either.
_worker = os.environ.get('PYTEST_XDIST_WORKER', '')
if _worker.startswith('gw') and _worker[2:].isdigit() and 'PYTEST_XDIST_TESTRUNUID' in os.environ:
    _workers = max(1, int(os.environ.get('PYTEST_XDIST_WORKER_COUNT', '1')))
    _base = int(os.environ['PYTEST_XDIST_TESTRUNUID'][:8], 16) % max(1, 100 // _workers)
    _domain = 1 + (_base * _workers + int(_worker[2:])) % 100
else:
    _domain = 1 + os.getpid() % 100
os.environ['ROS_DOMAIN_ID'] = os.environ.get('TRL_TEST_DOMAIN_ID', str(_domain))
# Loopback-only DDS sockets, the default env.sh sets too (docs/network.md); TRL_NETWORK=multi-host leaves it out.
# With that profile discovery is the profile's (SYSTEM_DEFAULT, unicast to 127.0.0.1): LOCALHOST would make
# rmw_fastrtps add a UDP transport of its own bound to all interfaces.
_profile = os.path.join(os.path.dirname(os.path.realpath(__file__)), 'trl_tools', 'config', 'fastdds_loopback.xml')
if os.environ.get('TRL_NETWORK') != 'multi-host':
    os.environ.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE', _profile)
    os.environ.setdefault('FASTDDS_DEFAULT_PROFILES_FILE', os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'])
_loopback = os.path.realpath(os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE', '')) == _profile
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SYSTEM_DEFAULT' if _loopback else 'LOCALHOST'
os.environ.setdefault('MUJOCO_GL', 'egl')

# The longest tests first: with 2 xdist workers one of them takes the longest tests while the other works
# through the rest, instead of the run's tail waiting for one of them.
LONG_FIRST = ('tests/test_trl_train_system.py', 'tests/test_experiment_system.py', 'tests/test_external_drivers.py',
              'trl_learning/test/test_a3c.py', 'tests/test_multi_host.py',
              'tests/test_batched_stepping.py', 'trl_learning/test/test_task_start_eval.py',
              'tests/test_multi_client_loss.py', 'tests/test_service_fuzz.py')
SLOW_CHOICES = ('skip', 'only', 'all')


def pytest_addoption(parser):
    # Issue 17's suite of < 6 min is the tests without @pytest.mark.slow (the end-to-end trainings of a minute
    # or more each); CI runs both tiers (.ci/run). Tests named on the command line always run.
    parser.addoption('--slow', choices=SLOW_CHOICES, default=os.environ.get('TRL_TEST_SLOW', 'skip'),
                     help='the end-to-end trainings marked slow: skip them (default), run only them, or all')


def _slow_tier(config, items):
    """Deselect by the --slow tier; only where the tests were not named (pytest ran its testpaths)."""
    tier = config.getoption('slow')
    if tier not in SLOW_CHOICES:  # TRL_TEST_SLOW set to something else: say so instead of guessing
        raise pytest.UsageError(f'TRL_TEST_SLOW={tier!r}: expected one of {", ".join(SLOW_CHOICES)}')
    if tier == 'all' or (tier == 'skip' and config.args_source != pytest.Config.ArgsSource.TESTPATHS):
        return items
    keep = [item for item in items if (item.get_closest_marker('slow') is not None) == (tier == 'only')]
    dropped = [item for item in items if item not in keep]
    if dropped:
        config.hook.pytest_deselected(items=dropped)
    return keep


def pytest_collection_modifyitems(config, items):
    def rank(item):
        path = item.nodeid.split('::')[0]
        return LONG_FIRST.index(path) if path in LONG_FIRST else len(LONG_FIRST)
    items[:] = _slow_tier(config, items)
    items.sort(key=rank)  # stable: the order within each file is kept
