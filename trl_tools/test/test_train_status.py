"""The launcher acts on the curriculum's status only once this launch's curriculum wrote it: a resumed run's
folder still holds the last run's status.json ('failed', say) until then, and must not be stopped by it."""
import json
import time

from trl_tools.run_end import read_status


def test_a_status_from_before_the_launch_is_not_acted_on(tmp_path):
    launched = time.time()
    (tmp_path / 'status.json').write_text(json.dumps({'state': 'failed', 'wall_time': launched - 60}))
    assert read_status(tmp_path, launched) == {}
    (tmp_path / 'status.json').write_text(json.dumps({'state': 'training', 'wall_time': launched + 1}))
    assert read_status(tmp_path, launched)['state'] == 'training'
    (tmp_path / 'status.json').write_text('{"state": ')  # torn or missing: nothing to act on
    assert read_status(tmp_path, launched) == {}
    assert read_status(tmp_path / 'nowhere', launched) == {}
