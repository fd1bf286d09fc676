"""metrics.csv after a kill: a half-written last row is cut, the step count goes on from the last row."""
from trl_learning.a3c import EpisodeOutcome
from trl_learning.training_stats import MetricsCsv, read_metrics


def _outcome(steps):
    o = EpisodeOutcome(0, 1, True, 5, 1.0, 1.0, steps)
    o.wall_time = 1.0
    return o


def test_a_resumed_csv_cuts_a_torn_row_and_reports_its_last_step_count(tmp_path):
    path = tmp_path / 'metrics.csv'
    m = MetricsCsv(path)
    for steps in (10, 20):
        m.append(_outcome(steps))
    m.close()
    with open(path, 'a') as f:
        f.write('1.000,30,0,1')  # killed mid-row: no newline
    resumed = MetricsCsv(path)
    assert resumed.last_env_steps == 20
    resumed.append(_outcome(25))
    resumed.close()
    rows = read_metrics(path)
    assert [r['env_steps'] for r in rows] == [10, 20, 25]
    assert path.read_text().count('\n') == 4  # header + 3 whole rows
