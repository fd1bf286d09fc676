"""The licence every package declares is the one the repository ships: package.xml says Apache-2.0 (each package's
setup.py too), and LICENSE at the top is the Apache License 2.0 text, unchanged (its terms end where the standard
text's do)."""
import hashlib
import re

import pytest

from helpers.ros_proc import REPO

PACKAGES = ('trl_msgs', 'trl_common', 'trl_sim', 'trl_learning', 'trl_tools', 'trl_driver_template')
APACHE_2_0_SHA256 = 'cfc7749b96f63bd31c3c42b5c471bf756814053e847c10f3eb003417bc523d30'  # apache.org's LICENSE-2.0.txt


def test_the_repository_ships_the_apache_2_0_text():
    text = (REPO / 'LICENSE').read_bytes()
    assert b'Apache License' in text and b'Version 2.0, January 2004' in text
    assert hashlib.sha256(text).hexdigest() == APACHE_2_0_SHA256


@pytest.mark.parametrize('pkg', PACKAGES)
def test_every_package_declares_it(pkg):
    xml = (REPO / pkg / 'package.xml').read_text()
    assert re.findall(r'<license>([^<]*)</license>', xml) == ['Apache-2.0']
    setup = REPO / pkg / 'setup.py'
    if setup.exists():
        assert "license='Apache-2.0'" in setup.read_text()
