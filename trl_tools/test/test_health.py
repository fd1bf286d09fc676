"""trl health: every check passes on a set-up machine, and a failing check is reported, not raised."""
from trl_tools import cli, health


def test_all_checks_pass_here():
    results = health.run_checks()
    assert [r.name for r in results] == ['ros', 'trl packages', 'mujoco', 'torch']
    assert all(r.ok for r in results), health.format_report(results)
    assert health.format_report(results).splitlines()[-1] == 'healthy'


def test_render_rate_is_measured():
    fps = health.measure_render_fps(seconds=0.2)
    assert fps > 10  # a real frame rate, measured; the 2,000+ goal lives in bench/, not here


def test_a_failing_check_is_reported():
    def check_broken():
        raise RuntimeError('no EGL display')
    results = health.run_checks([check_broken])
    assert not results[0].ok and results[0].name == 'broken'
    assert 'RuntimeError: no EGL display' in results[0].detail
    assert health.format_report(results).endswith('1 check(s) failed')


def test_cli_without_a_command_prints_help_and_fails(capsys):
    assert cli.main([]) == 2
    assert 'usage: trl' in capsys.readouterr().out


def test_cli_health_exits_zero(capsys):
    assert cli.main(['health']) == 0
    assert 'healthy' in capsys.readouterr().out
