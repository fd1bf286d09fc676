"""ament_flake8 on this package (sources and tests), as ros2/examples ships it, with a line length of 120 (the
project's: the code is wrapped at 120, see the README's Tests section)."""
import pathlib

import pytest
from ament_flake8.main import main_with_errors

PACKAGE = pathlib.Path(__file__).resolve().parents[1]


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8():
    rc, errors = main_with_errors(argv=['--linelength', '120', str(PACKAGE)])
    assert rc == 0, f'Found {len(errors)} code style errors / warnings:\n' + '\n'.join(errors)
