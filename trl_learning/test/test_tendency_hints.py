"""Hints computed from published weights (trl_learning.tendency_hints): the tendency service's own for the same
weights and frames, and a payload that is not one refused with the weights in use kept."""
import numpy as np

from trl_learning.tendency import TendencyClassifier
from trl_learning.tendency_hints import PublishedHints, read_payload, weights_payload
from trl_learning.tendency_inputs import ClassifierInputs


def _trained(seed=0):
    inputs = ClassifierInputs((5, 5), 'mono8', 'maze_codes', 10000)
    classifier = TendencyClassifier(inputs.net_shape, 'centered', epochs=3, seed=seed)
    rng = np.random.default_rng(seed)
    frames = [rng.integers(0, 5, size=(5, 5)).astype(np.uint8) for _ in range(20)]
    batch = inputs.batch([('mono8', lambda f=f: f) for f in frames])
    classifier.add_episode(batch[:10], True)
    classifier.add_episode(batch[10:], False)
    classifier.update()
    return classifier, frames, batch


def test_published_weights_give_the_classifiers_hints_and_zero_before_any():
    classifier, frames, batch = _trained()
    hints = PublishedHints()
    assert np.array_equal(hints(np.stack(frames)), np.zeros(20))
    hints.offer(weights_payload(classifier, (5, 5), 'mono8', 'maze_codes', 1))
    np.testing.assert_allclose(hints(np.stack(frames)), classifier.hints(batch), atol=1e-6)
    assert read_payload(weights_payload(classifier, (5, 5), 'mono8', 'maze_codes', 3))['trained_phase'] == 3


def test_a_payload_that_is_not_one_or_does_not_fit_is_refused_and_the_weights_stay():
    classifier, frames, batch = _trained()
    hints = PublishedHints()
    hints.offer(weights_payload(classifier, (5, 5), 'mono8', 'maze_codes', 1))
    expected = hints(np.stack(frames))
    other = TendencyClassifier((3, 4, 4), 'centered')  # an RGB 4 x 4 classifier: other layers
    for bad in (b'not a payload', b'', weights_payload(other, (4, 4, 3), 'rgb8', 'rgb8', 1)):
        hints.offer(bad)
        np.testing.assert_allclose(hints(np.stack(frames)), expected, atol=1e-9)
    assert hints.refused == 3 and 'does not fit' in hints.last_refusal
