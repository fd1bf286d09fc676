"""ament_flake8 on this package (sources and tests), as ros2/examples ships it, with a line length of 120 (the
project's: the code is wrapped at 120, see the README's Tests section)."""
import pathlib

import ament_flake8
import pytest
from ament_flake8.main import main_with_errors

PACKAGE = pathlib.Path(__file__).resolve().parents[1]


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8(tmp_path):
    # ament's configuration, checked in one process: flake8's default forks a pool, and a fork of this pytest
    # process (rclpy's and torch's threads from earlier tests) crashed once with a segfault in the child
    config = tmp_path / 'flake8.ini'
    ament = pathlib.Path(ament_flake8.__file__).parent / 'configuration' / 'ament_flake8.ini'
    config.write_text(ament.read_text().rstrip() + '\njobs = 1\n')
    rc, errors = main_with_errors(argv=['--config', str(config), '--linelength', '120', str(PACKAGE)])
    assert rc == 0, f'Found {len(errors)} code style errors / warnings:\n' + '\n'.join(errors)
