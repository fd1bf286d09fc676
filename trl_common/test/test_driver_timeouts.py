"""Each driver service's deadline (trl_common.driver_timeouts), without ROS: the defaults, the lookup by service
name, the refusals naming the parameter, and the parameters' descriptions inherited by the node configs."""
import pytest

from trl_common.driver_timeouts import DriverTimeoutParameters, DriverTimeouts
from trl_common.typed_params import field_docs


def test_defaults_lookup_and_refusals():
    t = DriverTimeouts()
    assert (t.of('reset'), t.of('set_state'), t.of('step'), t.of('get_state')) == (60.0, 60.0, 30.0, 30.0)
    assert DriverTimeouts(step_s=2.0).of('step_batch') == 2.0  # a sim node's batch has the step's deadline
    assert DriverTimeoutParameters(set_state_timeout_s=90.0).driver_timeouts(1.0).of('set_state') == 90.0
    with pytest.raises(ValueError, match=r'parameter set_state_timeout_s = 0.5: must be >= service_retry_s \(1.0\)'):
        DriverTimeoutParameters(set_state_timeout_s=0.5).driver_timeouts(1.0)
    with pytest.raises(ValueError, match='parameter step_timeout_s = -1'):
        DriverTimeoutParameters(step_timeout_s=-1).driver_timeouts(1.0)
    with pytest.raises(AttributeError):
        t.of('teleport')


def test_a_config_inherits_the_parameters_and_their_descriptions():
    import dataclasses

    @dataclasses.dataclass
    class NodeConfig(DriverTimeoutParameters):
        rate: float = 1.0
        """Its own parameter."""

    docs = field_docs(NodeConfig)
    assert docs['rate'] == 'Its own parameter.'
    assert docs['set_state_timeout_s'].startswith("Seconds a driver's ~/set_state may take")
    assert set(f.name for f in dataclasses.fields(NodeConfig)) >= {'reset_timeout_s', 'get_state_timeout_s'}
