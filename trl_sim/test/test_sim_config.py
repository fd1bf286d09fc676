"""sim_node's configuration checked without ROS (the node exits 2 with the message; tests/ shows that once)."""
import pytest

from trl_sim.sim_config import SimNodeConfig


@pytest.mark.parametrize('fields,needle', [({'mode': 'fast'}, "parameter mode = 'fast'"),
                                           ({'rate_hz': -1.0}, 'parameter rate_hz = -1.0: must be > 0'),
                                           ({'max_steps': -5}, 'parameter max_steps = -5: must be >= 0'),
                                           ({'envs': 0}, 'parameter envs = 0: must be >= 1'),
                                           ({'image_qos': 'fast'},
                                            r"parameter image_qos = 'fast': one of \['sensor_data', 'reliable'\]")])
def test_refusals_name_the_parameter(fields, needle):
    with pytest.raises(ValueError, match=needle):
        SimNodeConfig(**fields).validate()
    assert SimNodeConfig().validate().mode == 'lockstep'


def test_several_environments_share_the_task_not_their_state():
    from trl_sim.sim_envs import env_namespaces, make_envs, reset_seed
    assert env_namespaces(1) == [''] and env_namespaces(3) == ['env0', 'env1', 'env2']
    assert [reset_seed(5, k) for k in range(3)] == [5, 6, 7] and reset_seed(-1, 2) is None
    one = make_envs(SimNodeConfig(task='maze9', seed=4, envs=1).validate())
    three = make_envs(SimNodeConfig(task='maze9', seed=4, envs=3).validate())
    assert len(one) == 1 and len(three) == 3 and len({id(t) for t in three}) == 3
    assert all((t.grid == one[0].grid).all() for t in three)  # one task: the layout of seed 4
    three[1].step(2)
    assert three[0].get_state() == one[0].get_state() != three[1].get_state()


def test_sim_time_is_refused_in_free_run_mode_and_the_clock_counts_steps():
    from trl_sim.sim_clock import SimClock
    with pytest.raises(ValueError, match='use_sim_time = true with mode free_run: .* publishes no /clock'):
        SimNodeConfig(mode='free_run').validate().check_sim_time(True)
    SimNodeConfig(mode='free_run').validate().check_sim_time(False)
    SimNodeConfig().validate().check_sim_time(True)  # lockstep: it publishes /clock
    published = []
    clock = SimClock(0.04, published.append)
    assert [clock.tick() for _ in range(3)] == [40_000_000, 80_000_000, 120_000_000] == published
    assert clock.sec_nanosec() == (0, 120_000_000)
    with pytest.raises(ValueError, match='must be > 0'):
        SimClock(0.0)
