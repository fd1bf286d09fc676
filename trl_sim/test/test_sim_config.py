"""sim_node's configuration checked without ROS (the node exits 2 with the message; tests/ shows that once)."""
import pytest

from trl_sim.sim_config import SimNodeConfig


@pytest.mark.parametrize('fields,needle', [({'mode': 'fast'}, "parameter mode = 'fast'"),
                                           ({'rate_hz': -1.0}, 'parameter rate_hz = -1.0: must be > 0'),
                                           ({'max_steps': -5}, 'parameter max_steps = -5: must be >= 0'),
                                           ({'envs': 0}, 'parameter envs = 0: must be >= 1')])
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
