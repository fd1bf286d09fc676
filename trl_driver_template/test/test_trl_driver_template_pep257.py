"""ament_pep257 on this package, as ros2/examples ships it, minus the checks the project's docstring style does
not follow, on purpose (the README's Tests section says why): a summary may run over several lines (D205, D400,
D415), starts on the first line (D213), needs no imperative mood (D401), may begin with an identifier in its own case
(D403), and closing quotes may end the last line (D209)."""
import pathlib

import pytest
from ament_pep257.main import main

PACKAGE = pathlib.Path(__file__).resolve().parents[1]
HOUSE_STYLE = 'D205,D209,D213,D400,D401,D403,D415'


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257():
    rc = main(argv=[str(PACKAGE), '--add-ignore', HOUSE_STYLE])  # paths first: --add-ignore takes several
    assert rc == 0, 'Found code style errors / warnings'
