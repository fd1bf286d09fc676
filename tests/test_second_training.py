"""Two trainings on one ROS domain would answer each other's calls (the same /trl names): `trl train` refuses to
start next to a running node suite, naming what it found and what to do, and leaves no run folder behind."""
import subprocess

import pytest

from helpers.thread_node import ThreadNode
from helpers.train_run import TRL

pytestmark = pytest.mark.ros


def test_a_second_training_on_the_same_domain_is_refused(tmp_path):
    other = ThreadNode('policy_node', namespace='/trl')  # another training's policy node, on this domain
    other.start('other training')
    try:
        out = subprocess.run([TRL, 'train', 'maze7', '--budget-steps', '100', '--runs', str(tmp_path / 'runs')],
                             capture_output=True, text=True, timeout=120)
    finally:
        other.close()
    assert out.returncode == 2, out.stdout[-2000:] + out.stderr[-2000:]
    assert 'another training runs on ROS domain' in out.stderr and '/trl/policy_node up' in out.stderr
    assert 'export ROS_DOMAIN_ID=N' in out.stderr
    assert not (tmp_path / 'runs').exists()  # refused before the run folder is made


def test_a_node_in_the_graph_that_does_not_answer_is_not_a_training():
    """A node killed a moment ago stays in the DDS graph until its lease runs out; it answers nothing. Here: a
    /trl/policy_node whose executor is stopped (in the graph, silent)."""
    from trl_tools.ros.graph_check import running_suite
    silent = ThreadNode('policy_node', namespace='/trl')  # never spun: its parameter service does not answer
    try:
        assert running_suite(discovery_s=1.0, answer_s=1.0) == []
    finally:
        silent.close()
    answering = ThreadNode('curriculum_node', namespace='/trl')
    answering.start('answering')
    try:
        assert running_suite() == ['/trl/curriculum_node']
    finally:
        answering.close()
