"""A trl_msgs service call between two OS processes over Fast DDS (not two nodes in one process)."""
import math

import pytest
from trl_msgs.msg import TaskState
from trl_msgs.srv import GetState, SetState

from helpers.ros_proc import REPO, call_service, python, ros_client, start_process, stop_process

pytestmark = pytest.mark.ros


@pytest.fixture
def server(tmp_path):
    proc = start_process([python(), str(REPO / 'tests/helpers/task_state_server.py')], tmp_path / 'server.log')
    yield proc
    assert stop_process(proc) == 0, (tmp_path / 'server.log').read_text()


def test_set_then_get_state_across_processes(server):
    with ros_client('client') as (node, executor):
        set_client = node.create_client(SetState, '/trl_test/task_state_server/set_state')
        get_client = node.create_client(GetState, '/trl_test/task_state_server/get_state')
        assert set_client.wait_for_service(timeout_sec=20.0), 'server never appeared'
        assert get_client.wait_for_service(timeout_sec=20.0)

        state = TaskState()
        state.joints.name = ['shoulder_pan_joint']
        state.joints.position = [0.25]
        state.extra_names, state.extra_values = ['green_basket'], [2.0]
        ok = call_service(node, executor, set_client, SetState.Request(state=state))
        assert ok.success, ok.message

        bad = TaskState()
        bad.joints.name, bad.joints.position = ['shoulder_pan_joint'], [math.nan]
        refused = call_service(node, executor, set_client, SetState.Request(state=bad))
        assert not refused.success and 'non-finite' in refused.message

        got = call_service(node, executor, get_client, GetState.Request())
        assert got.success
        assert list(got.state.joints.name) == ['shoulder_pan_joint']
        assert list(got.state.joints.position) == [0.25]  # the refused NaN state did not land
        assert list(got.state.extra_values) == [2.0]
        assert server.poll() is None
