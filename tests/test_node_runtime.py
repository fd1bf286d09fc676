"""trl_common.ros.node_runtime.run_node, the life of every trl-ros executable, in a child process: a Ctrl-C that
comes while the node is being built is a clean stop (exit 0, no traceback), any other failure there still is one.
CI caught the first as a race: a test stopped a sim node that had not finished its constructor, and rclpy's
SIGINT handler had shut the context down under it ("publisher's context is invalid", exit 1)."""
import subprocess
import sys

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
