"""The suite's two tiers (conftest.py): `./trl test` leaves the tests marked slow out, `--slow only` runs just
them, `--slow all` everything, a slow test named on the command line runs anyway, and a bad tier is refused."""
import os
import subprocess

from helpers.ros_proc import REPO

SLOW = 'trl_learning/test/test_a3c.py::test_seeded_run_learns_a_small_maze_from_its_start'


def _collected(*args, env=None):
    out = subprocess.run(['pytest', '--collect-only', '-q', '-p', 'no:cacheprovider', *args], cwd=REPO,
                         capture_output=True, text=True, timeout=120, env=env)
    assert out.returncode in (0, 5), out.stdout + out.stderr
    return {line for line in out.stdout.splitlines() if '::' in line}, out.stdout


def test_the_default_run_leaves_the_slow_tier_out_and_the_tiers_add_up():
    default, text = _collected()
    slow, _ = _collected('--slow', 'only')
    every, _ = _collected('--slow', 'all')
    assert SLOW in slow and SLOW not in default
    assert len(slow) >= 5 and not slow & default and slow | default == every
    assert f'({len(slow)} deselected)' in text  # said, not silently dropped


def test_a_slow_test_named_on_the_command_line_runs_and_a_bad_tier_is_refused():
    named, _ = _collected(SLOW)
    assert named == {SLOW}
    bad = subprocess.run(['pytest', '--collect-only', '-q', '--slow', 'never'], cwd=REPO, capture_output=True,
                         text=True, timeout=120)
    assert bad.returncode == 4 and "invalid choice: 'never'" in bad.stderr


def test_a_bad_trl_test_slow_is_named_and_the_long_first_list_names_real_files():
    out = subprocess.run(['pytest', '--collect-only', '-q', SLOW], cwd=REPO, capture_output=True, text=True,
                         timeout=120, env=dict(os.environ, TRL_TEST_SLOW='sometimes'))
    assert out.returncode != 0
    assert "TRL_TEST_SLOW='sometimes': expected one of skip, only, all" in out.stdout + out.stderr
    import conftest
    assert [path for path in conftest.LONG_FIRST if not (REPO / path).is_file()] == []
