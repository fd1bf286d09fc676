"""trl_common.ros.driver_client against a real sim node in another process: the one client the learner uses for
a driver's four services. Answers come back as responses, refusals as DriverRefused naming the service and the
driver's reason, a driver that is not there as ServiceError after timeout_s, bad arguments at construction."""
import pytest

from helpers.ros_proc import REPO, start_process, stop_process
from trl_common.ros import convert
from trl_common.ros.driver_client import DriverClient, DriverRefused
from trl_common.ros.service_link import ServiceError, ServiceLink
from trl_common.task_types import TaskState

pytestmark = pytest.mark.ros
SIM = str(REPO / 'ros2_ws/install/trl_sim/lib/trl_sim/sim_node')


@pytest.fixture
def link(tmp_path):
    proc = start_process([SIM, '--ros-args', '-p', 'task:=maze7', '-p', 'seed:=3', '-r', '__ns:=/dc'],
                         tmp_path / 'sim.log')
    client_link = ServiceLink('driver_client_test', timeout_s=30.0, retry_after_s=1.0)
    try:
        # up before any test runs: a test that never calls the sim would otherwise stop it while it is still
        # importing or building itself, and the teardown's clean exit would be left to chance
        DriverClient(client_link, '/dc/sim_node').get_state()
        yield client_link
    finally:
        client_link.close()
        assert stop_process(proc) == 0, (tmp_path / 'sim.log').read_text()


def test_the_four_services_and_a_refusal(link):
    driver = DriverClient(link, '/dc/sim_node/')  # a trailing slash is dropped
    start = driver.reset()
    assert start.observation.image.encoding == 'mono8' and list(start.state.extra_names) == ['row', 'col', 'steps']
    moved = driver.step(2)
    assert moved.success and not moved.terminated and list(moved.reward.names) == ['task']
    here = driver.get_state().state
    assert convert.state_from_msg(here).extra_values != convert.state_from_msg(start.state).extra_values
    back = driver.set_state(start.state)
    assert list(back.observation.image.data) == list(start.observation.image.data)
    assert convert.state_from_msg(driver.get_state().state).extra_values[:2] == \
        convert.state_from_msg(start.state).extra_values[:2]

    outside = convert.state_to_msg(TaskState(extra_names=['row', 'col'], extra_values=[99.0, 0.0]))
    with pytest.raises(DriverRefused, match=r'^/dc/sim_node/set_state refused: .*cell \[99, 0\] is outside'):
        driver.set_state(outside)
    with pytest.raises(DriverRefused, match=r'^/dc/sim_node/step refused: action 7 out of range'):
        driver.step(7)
    assert convert.state_from_msg(driver.get_state().state).extra_values[:2] == \
        convert.state_from_msg(start.state).extra_values[:2]  # nothing changed by the refusals


def test_a_driver_that_is_not_there_and_bad_arguments(link):
    quick = ServiceLink('driver_client_test_quick', timeout_s=1.0, retry_after_s=0.5)
    try:
        with pytest.raises(ServiceError, match=r'^/nobody/sim_node/reset: no such service after 1.0 s'):
            DriverClient(quick, '/nobody/sim_node').reset()
    finally:
        quick.close()
    with pytest.raises(ValueError, match='fully qualified'):
        DriverClient(link, 'sim_node')
    with pytest.raises(ValueError, match='must be > 0'):
        ServiceLink('bad', timeout_s=0.0)


def test_the_curriculum_sends_states_back_in_the_frame_the_driver_reports():
    """A driver whose states are in 'odom' gets every set_state in 'odom' (the curriculum's walks, the keyframe
    check's restore), not in a fixed 'world'; one that names no frame gets 'world'."""
    from helpers.stub_driver import StubDriver
    from trl_learning.ros.state_driver import RosStateDriver
    for frame, expected in (('odom', 'odom'), ('', 'world')):
        stub = StubDriver(f'/frames_{frame or "none"}/driver', frame_id=frame)
        link = ServiceLink(f'frame_test_{frame or "none"}', timeout_s=10.0, retry_after_s=0.5)
        try:
            driver = RosStateDriver(link, stub.prefix, 4)
            state = driver.reset()
            driver.set_state(state)
            driver.try_states([state], link)
            assert driver.frame_id == expected and stub.set_frames == [expected] * 3
            assert driver.state_msg(state).header.frame_id == expected
        finally:
            link.close()
            stub.close()


def test_each_service_has_its_own_deadline():
    """DriverTimeouts: a step that never answers fails after step_s (not the link's 30 s), a slow step within
    step_s is answered, and reset / set_state of a driver that is not there fail after their own deadlines."""
    import time
    from helpers.stub_driver import StubDriver
    from trl_common.driver_timeouts import DriverTimeouts
    timeouts = DriverTimeouts(reset_s=1.0, set_state_s=1.5, step_s=2.0, get_state_s=30.0)
    link = ServiceLink('deadline_test', timeout_s=30.0, retry_after_s=0.25)
    silent, slow = StubDriver('/deadline_silent/driver', step='silent'), \
        StubDriver('/deadline_slow/driver', step='slow', delay_s=1.2)
    try:
        driver = DriverClient(link, silent.prefix, timeouts)
        driver.reset()  # answered: only the step is silent
        began = time.monotonic()
        with pytest.raises(ServiceError, match=r'^/deadline_silent/driver/step: no answer to \d+ attempts within '
                                               r'2.0 s'):
            driver.step(0)
        assert time.monotonic() - began < 10.0
        assert DriverClient(link, slow.prefix, timeouts).step(0).success  # 1.2 s: retried, answered in time
        nobody = DriverClient(link, '/deadline_nobody/driver', timeouts)
        with pytest.raises(ServiceError, match=r'/reset: no such service after 1.0 s'):
            nobody.reset()
        with pytest.raises(ServiceError, match=r'/set_state: no such service after 1.5 s'):
            nobody.set_state(convert.state_to_msg(TaskState()))
    finally:
        link.close()
        silent.close()
        slow.close()
