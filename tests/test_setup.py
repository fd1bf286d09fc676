"""scripts/setup.sh: a second run is a no-op, bad input is refused clearly, an interrupted run is not trusted."""
import os
import shutil
import signal
import subprocess
import time

import pytest

from helpers.ros_proc import REPO


def _run(args=(), env=None, cwd=REPO, timeout=600):
    return subprocess.run([str(cwd / 'scripts' / 'setup.sh'), *args], capture_output=True, text=True, timeout=timeout,
                          cwd=cwd, env=env or os.environ.copy())


def _mtimes(*paths):
    return [p.stat().st_mtime_ns for p in paths]


@pytest.mark.timeout(900)  # a (re)build of the environment
def test_second_run_is_a_no_op():
    first = _run()
    assert first.returncode == 0, first.stderr
    watched = [REPO / '.venv' / 'current' / '.complete', REPO / 'ros2_ws' / 'install' / '.trl-build-stamp']
    before = _mtimes(*watched)
    t0 = time.monotonic()
    second = _run()
    elapsed = time.monotonic() - t0
    assert second.returncode == 0, second.stderr
    assert 'building' not in second.stderr, second.stderr
    assert 'ready' in second.stderr
    assert _mtimes(*watched) == before
    assert elapsed < 30, f'a no-op setup took {elapsed:.1f} s'


def test_unsupported_python_names_the_supported_versions(tmp_path):
    fake = tmp_path / 'python3.9'
    fake.write_text('#!/bin/sh\necho 3.9\n')  # answers the version query the way Python 3.9 would
    fake.chmod(0o755)
    env = dict(os.environ, TRL_PYTHON=str(fake))
    env.pop('ROS_DISTRO', None)
    out = _run(env=env)
    assert out.returncode != 0
    assert 'Python 3.9' in out.stderr and '3.10' in out.stderr and '3.13' in out.stderr


def test_unknown_option_is_refused():
    out = _run(['--frobnicate'])
    assert out.returncode == 2 and "unknown option '--frobnicate'" in out.stderr


@pytest.fixture
def repo_copy(tmp_path):
    """A copy of the tracked tree that shares this checkout's venv (same key), with its own ros2_ws."""
    dst = tmp_path / 'repo'
    files = subprocess.run(['git', 'ls-files', '-co', '--exclude-standard'], cwd=REPO, capture_output=True,
                           text=True, check=True).stdout.split()
    for rel in files:
        src = REPO / rel
        if src.is_symlink() or not src.exists():
            continue
        (dst / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src, dst / rel)
    (dst / '.venv').symlink_to(REPO / '.venv')
    return dst


def _stand_in_colcon(folder, body):
    """An executable `colcon` that runs `body` (sh) instead of a build: the stamp logic is setup.sh's, not colcon's,
    and the real build is what every fresh clone (and CI) runs first anyway."""
    exe = folder / 'colcon'
    exe.write_text('#!/bin/sh\n' + body + '\n')
    exe.chmod(0o755)
    return str(exe)


def test_interrupted_build_is_not_trusted_by_the_next_run(repo_copy, tmp_path):
    (tmp_path / 'hang').mkdir()
    hang = _stand_in_colcon(tmp_path / 'hang', 'touch "$TRL_TEST_MARK"; exec sleep 120')
    mark = tmp_path / 'colcon-started'
    env = dict(os.environ, TRL_COLCON=hang, TRL_TEST_MARK=str(mark))
    # SIGINT at its default, as under a terminal's Ctrl-C (a test run started as a background job hands it ignored,
    # and a shell cannot undo that)
    proc = subprocess.Popen([str(repo_copy / 'scripts' / 'setup.sh')], cwd=repo_copy, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, env=env,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        for line in proc.stderr:  # wait until "colcon" is running, then Ctrl-C the whole group
            if 'building ros2_ws' in line:
                deadline = time.monotonic() + 30
                while not mark.exists() and time.monotonic() < deadline:
                    time.sleep(0.05)
                assert mark.exists(), 'setup.sh did not start the colcon it was given'
                os.killpg(proc.pid, signal.SIGINT)
                break
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode != 0
    assert not (repo_copy / 'ros2_ws' / 'install' / '.trl-build-stamp').exists()
    assert not (repo_copy / 'env.sh').exists()  # nothing claims a working environment yet

    (tmp_path / 'fail').mkdir()
    failing = _stand_in_colcon(tmp_path / 'fail', 'echo "CMake Error: stand-in"; exit 1')
    failed = _run(cwd=repo_copy, env=dict(os.environ, TRL_COLCON=failing))
    assert failed.returncode == 1 and 'colcon build failed' in failed.stderr and 'stand-in' in failed.stderr
    assert not (repo_copy / 'ros2_ws' / 'install' / '.trl-build-stamp').exists()
    assert not (repo_copy / 'env.sh').exists()

    (tmp_path / 'ok').mkdir()
    builds = tmp_path / 'builds'
    ok = _stand_in_colcon(tmp_path / 'ok', f'echo built >> "{builds}"; mkdir -p install; touch install/setup.bash')
    again = _run(cwd=repo_copy, env=dict(os.environ, TRL_COLCON=ok))
    assert again.returncode == 0, again.stderr
    assert 'building ros2_ws' in again.stderr  # it redid the interrupted part
    assert (repo_copy / 'env.sh').exists()
    assert (repo_copy / 'ros2_ws' / 'install' / '.trl-build-stamp').exists()
    assert builds.read_text().count('built') == 1

    third = _run(cwd=repo_copy, env=dict(os.environ, TRL_COLCON=ok))  # nothing changed: no build
    assert third.returncode == 0 and 'building ros2_ws' not in third.stderr, third.stderr
    (repo_copy / 'trl_sim' / 'trl_sim' / 'new_module.py').write_text('')  # a new file needs install symlinks
    fourth = _run(cwd=repo_copy, env=dict(os.environ, TRL_COLCON=ok))
    assert fourth.returncode == 0 and 'building ros2_ws' in fourth.stderr, fourth.stderr
    (repo_copy / 'trl_sim' / 'trl_sim' / 'new_module.py').write_text('x = 1\n')  # an edited .py is live already
    fifth = _run(cwd=repo_copy, env=dict(os.environ, TRL_COLCON=ok))
    assert fifth.returncode == 0 and 'building ros2_ws' not in fifth.stderr, fifth.stderr
    assert builds.read_text().count('built') == 2


def test_a_rebuild_beside_running_nodes_of_the_workspace_warns(repo_copy, tmp_path):
    (tmp_path / 'ok').mkdir()
    ok = _stand_in_colcon(tmp_path / 'ok', 'mkdir -p install; touch install/setup.bash')
    env = dict(os.environ, TRL_COLCON=ok)
    assert _run(cwd=repo_copy, env=env).returncode == 0
    node = repo_copy / 'ros2_ws' / 'install' / 'trl_sim' / 'lib' / 'trl_sim' / 'sim_node'
    # a process of this workspace (its command line names the installed executable, as a node's does)
    proc = subprocess.Popen(['bash', '-c', f'exec -a "{node}" sleep 60'])
    try:
        (repo_copy / 'trl_sim' / 'trl_sim' / 'new_module.py').write_text('')  # a new file: a rebuild
        out = _run(cwd=repo_copy, env=env)
    finally:
        proc.kill()
        proc.wait()
    assert out.returncode == 0 and 'building ros2_ws' in out.stderr
    assert f'warning: rebuilding ros2_ws while processes of this workspace run (pids {proc.pid})' in out.stderr
    quiet = _run(cwd=repo_copy, env=env)  # nothing to rebuild: nothing to warn of
    assert 'warning' not in quiet.stderr


def test_a_missing_system_package_prints_the_exact_install_line(tmp_path):
    """cmake hidden from PATH: the check names the Debian package in a ready-to-run apt-get line."""
    import sys
    fake = tmp_path / 'bin'
    fake.mkdir()
    for tool in ('bash', 'g++', 'make', 'ldconfig', 'grep', 'id', 'env'):
        found = shutil.which(tool) or shutil.which(tool, path='/usr/sbin:/sbin')
        if found:
            (fake / tool).symlink_to(found)
    out = subprocess.run(['bash', str(REPO / 'scripts' / 'system_packages.sh'), sys.executable, '--check-only'],
                         capture_output=True, text=True, timeout=60, env={'PATH': str(fake)})
    assert out.returncode == 1
    assert 'sudo apt-get install -y --no-install-recommends cmake' in out.stderr
    everything = subprocess.run(['bash', str(REPO / 'scripts' / 'system_packages.sh'), sys.executable,
                                 '--check-only'], capture_output=True, text=True, timeout=60)
    assert everything.returncode == 0 and everything.stderr == ''  # this machine has them all
