"""sim_node's configuration checked without ROS (the node exits 2 with the message; tests/ shows that once)."""
import pytest

from trl_sim.sim_config import SimNodeConfig


@pytest.mark.parametrize('fields,needle', [({'mode': 'fast'}, "parameter mode = 'fast'"),
                                           ({'rate_hz': -1.0}, 'parameter rate_hz = -1.0: must be > 0'),
                                           ({'max_steps': -5}, 'parameter max_steps = -5: must be >= 0')])
def test_refusals_name_the_parameter(fields, needle):
    with pytest.raises(ValueError, match=needle):
        SimNodeConfig(**fields).validate()
    assert SimNodeConfig().validate().mode == 'lockstep'
