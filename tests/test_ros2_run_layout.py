"""The `ros2 run` layout: each package's executables live at install/<pkg>/lib/<pkg>/<exe> and start."""
import ast
import os
import subprocess

import pytest

from helpers.ros_proc import REPO

INSTALL = REPO / 'ros2_ws' / 'install'
PYTHON_PACKAGES = ('trl_common', 'trl_sim', 'trl_learning', 'trl_tools', 'trl_driver_template')


def console_scripts(pkg):
    """Executable names declared in <pkg>/setup.py's console_scripts, read without running setup.py."""
    tree = ast.parse((REPO / pkg / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values):
                if isinstance(key, ast.Constant) and key.value == 'console_scripts':
                    return [ast.literal_eval(e).split('=')[0].strip() for e in value.elts]
    return []


EXECUTABLES = [(pkg, exe) for pkg in PYTHON_PACKAGES for exe in console_scripts(pkg)]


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
