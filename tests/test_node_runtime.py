"""trl_common.ros.node_runtime.run_node, the life of every trl-ros executable, in a child process: a Ctrl-C that
comes while the node is being built is a clean stop (exit 0, no traceback), any other failure there still is one.
CI caught the first as a race: a test stopped a sim node that had not finished its constructor, and rclpy's
SIGINT handler had shut the context down under it ("publisher's context is invalid", exit 1).
Earlier still, while an executable imports its node module (trl_common.early_stop) or while the policy node's
object is built (run_working_node), a real SIGINT or SIGTERM is a clean stop too."""
import os
import signal
import subprocess
import sys
import time

import pytest

pytestmark = pytest.mark.ros

CHILD = """
import sys
import rclpy
from trl_common.ros.node_runtime import run_node


def make():
    if sys.argv[1] == 'ctrl_c':
        rclpy.get_default_context().try_shutdown()  # what rclpy's SIGINT handler does, mid-build
    else:
        raise RuntimeError('a bug in the constructor')
    return rclpy.create_node('built_during_ctrl_c')


sys.exit(run_node('runtime_test', make, 'usage', args=[]))
"""


def _run(case):
    return subprocess.run([sys.executable, '-c', CHILD, case], capture_output=True, text=True, timeout=60)


def test_ctrl_c_while_the_node_is_built_is_a_clean_stop():
    done = _run('ctrl_c')
    assert done.returncode == 0, done.stderr
    assert 'Traceback' not in done.stderr


def test_another_failure_while_the_node_is_built_still_fails_with_its_traceback():
    done = _run('bug')
    assert done.returncode == 1
    assert 'RuntimeError: a bug in the constructor' in done.stderr


WORKING_CHILD = """
import os
import signal
import sys
import threading
import time
import rclpy
from trl_common.ros.node_runtime import run_working_node


class Built:
    def __init__(self):
        self.node, self.stop = rclpy.create_node('stopped_while_built'), threading.Event()


def make():
    os.kill(os.getpid(), getattr(signal, sys.argv[1]))  # a stop while the node is being built
    time.sleep(20)
    return Built()


sys.exit(run_working_node('runtime_test', make, lambda obj: 3, 'usage', args=[]))
"""


@pytest.mark.parametrize('sig', ['SIGINT', 'SIGTERM'])
def test_a_stop_while_a_working_node_is_built_is_a_clean_stop(sig):
    start = time.monotonic()
    done = subprocess.run([sys.executable, '-c', WORKING_CHILD, sig], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr  # before: a KeyboardInterrupt traceback (-2), death by SIGTERM (-15)
    assert 'Traceback' not in done.stderr and time.monotonic() - start < 15  # it did not sleep out the build


SLOW_MODULE = """
import sys
import time
print('importing', flush=True)
time.sleep(30)


def main(args=None):
    return 5
"""

EARLY_CHILD = """
import signal
import sys
from trl_common.early_stop import main_of
if sys.argv[1] == 'handlers':  # after the import, the handlers are what they were before it
    main = main_of('fast_module')
    print(signal.getsignal(signal.SIGINT) is signal.default_int_handler,
          signal.getsignal(signal.SIGTERM) is signal.SIG_DFL, main())
else:
    sys.exit(main_of('slow_module')())
"""


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_a_stop_while_the_node_module_imports_is_a_clean_exit(tmp_path, sig):
    (tmp_path / 'slow_module.py').write_text(SLOW_MODULE)
    env = dict(os.environ, PYTHONPATH=f'{tmp_path}:{os.environ.get("PYTHONPATH", "")}')
    child = subprocess.Popen([sys.executable, '-c', EARLY_CHILD, 'slow'], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, env=env)
    try:
        assert child.stdout.readline() == 'importing\n'
        child.send_signal(sig)
        out, err = child.communicate(timeout=15)
    finally:
        child.kill()
    assert child.returncode == 0 and 'Traceback' not in err, err


def test_main_of_puts_the_signal_handlers_back_after_the_import(tmp_path):
    (tmp_path / 'fast_module.py').write_text('def main(args=None):\n    return 7\n')
    env = dict(os.environ, PYTHONPATH=f'{tmp_path}:{os.environ.get("PYTHONPATH", "")}')
    done = subprocess.run([sys.executable, '-c', EARLY_CHILD, 'handlers'], capture_output=True, text=True,
                          env=env, timeout=60)
    assert done.returncode == 0 and done.stdout.split() == ['True', 'True', '7'], done.stderr


SIGNALLED_CHILD = """
import os
import signal
import sys
import time
import rclpy
from trl_common.ros.node_runtime import run_node


def make():
    os.kill(os.getpid(), getattr(signal, sys.argv[1]))  # a real stop while the node is being built ...
    time.sleep(20)  # ... which waits (as a constructor waiting for its driver's task_spec does)
    return rclpy.create_node('signalled_while_built')


sys.exit(run_node('runtime_test', make, 'usage', args=[]))
"""


@pytest.mark.parametrize('sig', ['SIGINT', 'SIGTERM'])
def test_a_real_stop_while_a_node_is_built_ends_its_wait_at_once(sig):
    """rclpy's handlers call the KeyboardInterrupt handler installed before rclpy.init: before, a SIGTERM left the
    constructor's wait to run out (20 s here; 30 s for a curriculum node whose driver is not up)."""
    start = time.monotonic()
    done = subprocess.run([sys.executable, '-c', SIGNALLED_CHILD, sig], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and 'Traceback' not in done.stderr, done.stderr
    assert time.monotonic() - start < 15


def test_a_policy_node_stopped_while_its_driver_is_not_up_exits_at_once(tmp_path):
    """It waits for its driver's task_spec (service_timeout_s, 30 s); SIGTERM there ends the wait: exit 0 at
    once, not exit 1 after the timeout."""
    from helpers.ros_proc import REPO
    policy = str(REPO / 'ros2_ws/install/trl_learning/lib/trl_learning/policy_node')
    log = tmp_path / 'policy.log'
    with open(log, 'w') as out:
        child = subprocess.Popen([policy, '--ros-args', '-r', '__ns:=/nodriver',
                                  '-p', 'sim_node_format:=/nodriver/worker{worker}/sim_node'],
                                 stdout=out, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        time.sleep(4)  # started and waiting (under load it may still be importing: a clean exit too)
        start = time.monotonic()
        child.send_signal(signal.SIGTERM)
        rc = child.wait(timeout=60)
    finally:
        child.kill()
    assert rc == 0 and time.monotonic() - start < 10, log.read_text()
    assert 'Traceback' not in log.read_text()


MASK_CHILD = """
import os
import rclpy
from trl_common.ros.node_runtime import _init_rclpy
_init_rclpy(args=[])
node = rclpy.create_node('masks')
stops = (1 << 1) | (1 << 14)  # SIGINT (2) and SIGTERM (15) in /proc's SigBlk
blocked = []
for task in sorted(os.listdir('/proc/self/task')):
    status = open(f'/proc/self/task/{task}/status').read()
    mask = int(next(line.split()[1] for line in status.splitlines() if line.startswith('SigBlk:')), 16)
    blocked.append((int(task) == os.getpid(), mask & stops == stops))
print(len(blocked) > 1, [b for main, b in blocked if main], all(b for main, b in blocked if not main))
node.destroy_node()
rclpy.shutdown()
"""


def test_the_middleware_threads_that_init_starts_block_the_stop_signals_and_the_main_thread_does_not():
    """A stop the kernel handed to a DDS thread did not wake a main thread inside a blocking call (the 20 s
    sleep of the tests above, now and then): rclpy.init runs with the stops blocked, so they reach the main thread."""
    done = subprocess.run([sys.executable, '-c', MASK_CHILD], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ['True', '[False]', 'True'], done.stdout
