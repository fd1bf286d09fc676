"""The package boundaries, checked by importing every module (found by listing the packages, so no list goes stale):

- the core of every package (every module not under a `ros/` folder) imports with neither rclpy nor trl_msgs:
  it is unit-tested without ROS, and a robot driver or another middleware can reuse it;
- trl_common's core needs none of mujoco, torch and OpenCV, and trl_learning's core needs no mujoco;
- the learner (trl_learning, its ROS layer included) never imports trl_sim, and trl_sim never imports
  trl_learning: a robot integrator installs trl_msgs + trl_common + trl_learning and their own driver.
"""
import subprocess
import sys

import pytest

from helpers.ros_proc import REPO

PACKAGES = ('trl_common', 'trl_sim', 'trl_learning', 'trl_tools', 'trl_driver_template')


def modules(pkg, ros_layer):
    """Dotted names of `pkg`'s modules: the ROS layer (under ros/) or the core (everything else)."""
    root = REPO / pkg / pkg
    found = []
    for f in sorted(root.rglob('*.py')):
        rel = f.relative_to(root.parent).with_suffix('')
        if ('ros' in rel.parts[1:-1]) == ros_layer:  # a folder named ros below the package (ros/__init__ too)
            found.append('.'.join(rel.parts[:-1] if f.name == '__init__.py' else rel.parts))
    return found


def _import_with(blocked, names):
    """Import `names` in a fresh interpreter where every module in `blocked` (and its submodules) raises
    ImportError; return the failures, one line each."""
    code = ('import importlib, importlib.abc, sys\n'
            f'blocked = {tuple(blocked)!r}\n'
            'class Block(importlib.abc.MetaPathFinder):\n'
            '    def find_spec(self, name, path=None, target=None):\n'
            '        if name.split(".")[0] in blocked:\n'
            '            raise ImportError(f"{name} is not allowed here")\n'
            'sys.meta_path.insert(0, Block())\n'
            'bad = []\n'
            f'for name in {list(names)!r}:\n'
            '    try:\n'
            '        importlib.import_module(name)\n'
            '    except ImportError as exc:\n'
            '        bad.append(f"{name}: {exc}")\n'
            'print("\\n".join(bad) or "ok")')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=180)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


def test_the_listing_finds_the_layers():
    core = {pkg: modules(pkg, False) for pkg in PACKAGES}
    ros = {pkg: modules(pkg, True) for pkg in PACKAGES}
    assert 'trl_learning.a3c' in core['trl_learning'] and 'trl_sim.mujoco_task' in core['trl_sim']
    assert 'trl_common.task_types' in core['trl_common'] and 'trl_tools.train' in core['trl_tools']
    assert 'trl_learning.ros.curriculum_node' in ros['trl_learning'] and 'trl_sim.ros.sim_node' in ros['trl_sim']
    assert 'trl_common.ros.node_runtime' in ros['trl_common'] and 'trl_tools.ros.recorder' in ros['trl_tools']
    assert sum(map(len, core.values())) >= 40


@pytest.mark.parametrize('pkg,blocked', [
    ('trl_common', ('rclpy', 'trl_msgs', 'mujoco', 'torch', 'cv2')),
    ('trl_sim', ('rclpy', 'trl_msgs', 'trl_learning')),
    ('trl_learning', ('rclpy', 'trl_msgs', 'mujoco', 'trl_sim')),
    ('trl_tools', ('rclpy', 'trl_msgs')),
    ('trl_driver_template', ('rclpy', 'trl_msgs', 'trl_sim', 'trl_learning', 'torch', 'mujoco')),
])
def test_the_core_imports_without_what_it_must_not_need(pkg, blocked):
    assert _import_with(blocked, modules(pkg, False)) == 'ok'


@pytest.mark.parametrize('pkg,blocked', [
    ('trl_learning', ('trl_sim', 'mujoco')),
    ('trl_sim', ('trl_learning', 'torch')),
    ('trl_common', ('trl_sim', 'trl_learning', 'trl_tools', 'mujoco', 'torch')),
    # the template driver is written from the contract alone: trl_msgs and trl_common, nothing of the learner's
    # or the simulator's
    ('trl_driver_template', ('trl_sim', 'trl_learning', 'trl_tools', 'mujoco', 'torch')),
])
def test_the_ros_layer_keeps_the_package_boundary(pkg, blocked):
    assert _import_with(blocked, modules(pkg, True)) == 'ok'
