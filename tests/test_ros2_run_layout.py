"""The `ros2 run` layout: each package's executables live at install/<pkg>/lib/<pkg>/<exe> and start."""
import ast
import os
import pathlib
import signal
import subprocess
import time

import pytest

from helpers.ros_proc import REPO

INSTALL = REPO / 'ros2_ws' / 'install'
PYTHON_PACKAGES = ('trl_common', 'trl_sim', 'trl_learning', 'trl_tools', 'trl_driver_template')


def console_entries(pkg):
    """{executable: 'module:function'} of <pkg>/setup.py's console_scripts, read without running setup.py."""
    tree = ast.parse((REPO / pkg / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values):
                if isinstance(key, ast.Constant) and key.value == 'console_scripts':
                    pairs = [ast.literal_eval(e).split('=') for e in value.elts]
                    return {name.strip(): target.strip() for name, target in pairs}
    return {}


def console_scripts(pkg):
    """Executable names declared in <pkg>/setup.py's console_scripts."""
    return list(console_entries(pkg))


EXECUTABLES = [(pkg, exe) for pkg in PYTHON_PACKAGES for exe in console_scripts(pkg)]
NODES = [(pkg, exe) for pkg, exe in EXECUTABLES if exe != 'trl']  # the `trl` command line is not a node


@pytest.mark.parametrize('pkg', PYTHON_PACKAGES + ('trl_msgs',))
def test_package_is_in_the_ament_index(pkg):
    assert (INSTALL / pkg / 'share' / 'ament_index' / 'resource_index' / 'packages' / pkg).is_file()
    assert (INSTALL / pkg / 'share' / pkg / 'package.xml').is_file()


@pytest.mark.parametrize('pkg', PYTHON_PACKAGES)
def test_setup_cfg_puts_scripts_where_ros2_run_looks(pkg):
    cfg = (REPO / pkg / 'setup.cfg').read_text()
    assert f'script_dir=$base/lib/{pkg}' in cfg and f'install_scripts=$base/lib/{pkg}' in cfg
    assert (REPO / pkg / 'resource' / pkg).is_file()


def test_there_are_executables_to_check():
    assert ('trl_tools', 'trl') in EXECUTABLES


@pytest.mark.parametrize('pkg,exe', EXECUTABLES)
def test_executable_exists_and_starts(pkg, exe):
    path = INSTALL / pkg / 'lib' / pkg / exe
    assert path.is_file() and os.access(path, os.X_OK), f'{path} missing: ros2 run {pkg} {exe} would fail'
    out = subprocess.run([str(path), '--help'], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert 'usage' in out.stdout.lower()


@pytest.mark.parametrize('pkg', PYTHON_PACKAGES)
def test_colcon_test_runs_pytest(pkg):
    """colcon runs a package's tests with pytest only when setup.py's 'test' extra names pytest; otherwise it
    falls back to unittest and finds none of them (seen: 'Ran 0 tests')."""
    tree = ast.parse((REPO / pkg / 'setup.py').read_text())
    extras = [kw.value for node in ast.walk(tree) if isinstance(node, ast.Call)
              for kw in node.keywords if kw.arg == 'extras_require']
    assert extras and 'pytest' in ast.literal_eval(extras[0]).get('test', [])
    assert list((REPO / pkg / 'test').glob('test_*.py')), f'{pkg} has no tests for colcon test to run'


def test_every_node_executable_enters_through_its_packages_executables_module():
    """<pkg>.executables imports the node module with a stop before the node exists counted as a clean exit
    (trl_common.early_stop); an entry point straight to the node module's main would not be."""
    assert len(NODES) >= 6
    for pkg, exe in NODES:
        assert console_entries(pkg)[exe] == f'{pkg}.executables:{exe}'


def _catches(pid, sig):
    """Whether process `pid` has a handler of its own for `sig` (SigCgt of /proc/<pid>/status)."""
    try:
        status = pathlib.Path(f'/proc/{pid}/status').read_text()
    except OSError:
        return False
    caught = int(next(line.split()[1] for line in status.splitlines() if line.startswith('SigCgt:')), 16)
    return bool(caught >> (int(sig) - 1) & 1)


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
@pytest.mark.parametrize('pkg,exe', NODES)
def test_a_node_executable_stopped_as_it_starts_exits_cleanly(pkg, exe, sig, tmp_path):
    """The stop lands as soon as the process handles SIGTERM itself: with early_stop that is before its node
    module is imported (before: at rclpy.init, ~0.5-1 s later; a stop then ended in a traceback, exit 1/-2, or
    for SIGTERM death by it, -15, measured on sim_node stopped 0.05 and 0.3 s after its start)."""
    # parameters it could run with, so that a stop landing late (a slow poll under load) is still a clean stop
    args = (['--ros-args', '-p', 'topics:=["/early/x"]', '-p', f'output:={tmp_path / "bag"}']
            if exe == 'recorder' else [])
    child = subprocess.Popen([str(INSTALL / pkg / 'lib' / pkg / exe), *args], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while child.poll() is None and not _catches(child.pid, signal.SIGTERM):
            assert time.monotonic() < deadline, f'{exe}: never handled SIGTERM'
            time.sleep(0.001)
        child.send_signal(sig)
        out, err = child.communicate(timeout=60)
    finally:
        child.kill()
    assert child.returncode == 0 and 'Traceback' not in err, err
