"""Every paper constant has the paper's value; bad values name the parameter and its range."""
import dataclasses

import pytest

from trl_learning.trl_config import TRLConfig


def test_paper_defaults():
    c = TRLConfig()
    assert (c.tendency_scale, c.success_lower, c.success_upper) == (1e-3, 0.1, 0.9)
    assert (c.kernel_sigma, c.kernel_delta, c.revisit_threshold) == (1.0, 0.0, 0.9)
    assert (c.revisit_window_fraction, c.mastery_threshold, c.keyframe_coverage) == (0.2, 0.8, 0.3)
    c.validate()


def test_every_field_is_documented():
    import inspect
    source = inspect.getsource(TRLConfig)
    for field in dataclasses.fields(TRLConfig):
        after = source.split(f'    {field.name}:', 1)[1].split('\n', 2)[1]
        assert after.strip().startswith('"""'), f'{field.name} has no docstring'


@pytest.mark.parametrize('changes,needle', [
    (dict(success_lower=0.9, success_upper=0.9), 'success_lower (alpha = 0.9) must be < success_upper'),
    (dict(success_lower=0.95), 'must be < success_upper'),
    (dict(phase_size=0), 'phase_size = 0: must be an integer > 0'),
    (dict(phase_size=-3), 'phase_size'),
    (dict(tendency_scale=-1e-3), 'tendency_scale = -0.001: must be >= 0'),
    (dict(tendency_scale=float('nan')), 'tendency_scale = nan: must be a finite number'),
    (dict(kernel_sigma=0.0), 'kernel_sigma'),
    (dict(variant='florensa'), "variant = 'florensa': must be one of ('trl', 'rcg', 'plain')"),
    (dict(step_size_mode='auto'), 'step_size_mode'),
    (dict(max_walk_steps=0), 'max_walk_steps'),
    (dict(success_rollouts=0), 'success_rollouts'),
    (dict(keyframe_coverage=1.5), 'keyframe_coverage'),
    (dict(mastery_threshold=0.0), 'mastery_threshold'),
])
def test_bad_values_are_named(changes, needle):
    with pytest.raises(ValueError) as err:
        TRLConfig(**changes).validate()
    assert needle in str(err.value)
