"""The tendency classifier: separates separable data, drops its data after an update, maps p to hints."""
import numpy as np
import pytest

from trl_learning.tendency import TendencyClassifier, hint_from_probability


def _separable(rng, n, positive):
    x = rng.normal(size=(n, 4)).astype(np.float32)
    x[:, 0] = np.abs(x[:, 0]) + 0.5 if positive else -np.abs(x[:, 0]) - 0.5
    return x


def _fit(clf, rng, n_pos=200, n_neg=200, episodes=4):
    for _ in range(episodes):
        clf.add_episode(_separable(rng, n_pos // episodes, True), success=True)
        clf.add_episode(_separable(rng, n_neg // episodes, False), success=False)
    return clf.update()


def test_separates_a_separable_set_and_holds_nothing_after():
    rng = np.random.default_rng(0)
    clf = TendencyClassifier((4,), epochs=30, seed=0)
    report = _fit(clf, rng)
    assert report.samples == 400 and report.positives == 200
    assert report.accuracy >= 0.97
    assert clf.held_observations == 0  # no history: the phase's data is gone
    pos, neg = clf.probabilities(_separable(rng, 50, True)), clf.probabilities(_separable(rng, 50, False))
    assert (pos > 0.5).mean() >= 0.95 and (neg < 0.5).mean() >= 0.95


def test_class_imbalance_still_teaches_the_rare_class():
    rng = np.random.default_rng(1)
    clf = TendencyClassifier((4,), epochs=40, seed=1)
    _fit(clf, rng, n_pos=20, n_neg=380)  # 5 % positives
    assert (clf.probabilities(_separable(rng, 100, True)) > 0.5).mean() >= 0.9


def test_updates_start_from_the_previous_weights():
    """Phase 2 brings only positives. A classifier continued from phase 1 still knows negatives far better
    than one trained on phase 2 alone: the weights, not stored data, carry phase 1."""
    rng = np.random.default_rng(2)
    continued = TendencyClassifier((4,), epochs=30, seed=2)
    _fit(continued, rng)
    fresh = TendencyClassifier((4,), epochs=30, seed=2)
    phase2 = _separable(rng, 50, True)
    for clf in (continued, fresh):
        clf.add_episode(phase2, success=True)
        clf.update()
    assert continued.updates == 2 and continued.held_observations == 0
    negatives = _separable(rng, 200, False)
    right_continued = (continued.probabilities(negatives) < 0.5).mean()
    right_fresh = (fresh.probabilities(negatives) < 0.5).mean()
    assert right_continued > right_fresh + 0.3, (right_continued, right_fresh)


def test_hints_are_zero_before_the_first_update():
    clf = TendencyClassifier((4,))
    assert clf.hints(np.zeros((3, 4), np.float32)).tolist() == [0.0, 0.0, 0.0]


def test_hint_mappings():
    assert hint_from_probability([0.0, 0.25, 0.5, 1.0]).tolist() == [-1.0, -0.5, 0.0, 1.0]
    assert hint_from_probability([0.2, 0.5, 0.7], 'sign').tolist() == [-1.0, -1.0, 1.0]
    with pytest.raises(ValueError, match='hint mapping'):
        hint_from_probability([0.5], 'linear')


def test_images_train_with_the_cnn():
    rng = np.random.default_rng(3)
    bright = rng.integers(150, 256, size=(60, 8, 8), dtype=np.uint8)
    dark = rng.integers(0, 100, size=(60, 8, 8), dtype=np.uint8)
    clf = TendencyClassifier((8, 8), epochs=40, seed=3)
    clf.add_episode(bright, True)
    clf.add_episode(dark, False)
    assert clf.update().accuracy >= 0.95


def test_same_seed_same_classifier():
    outs = []
    for _ in range(2):
        clf = TendencyClassifier((4,), epochs=5, seed=7)
        _fit(clf, np.random.default_rng(7))
        outs.append(clf.probabilities(np.ones((2, 4), np.float32)))
    assert np.array_equal(outs[0], outs[1])


def test_bad_input_names_the_shape():
    clf = TendencyClassifier((4,))
    with pytest.raises(ValueError, match=r'shape \(5,\).*takes \(4,\)'):
        clf.add_episode(np.zeros((3, 5)), True)
    with pytest.raises(ValueError, match='NaN or inf'):
        clf.hints(np.full((1, 4), np.nan))
    with pytest.raises(ValueError, match='no labelled episodes'):
        clf.update()
    with pytest.raises(ValueError, match='hint_mapping'):
        TendencyClassifier((4,), hint_mapping='linear')


def test_state_dict_round_trip_and_shape_check():
    rng = np.random.default_rng(4)
    a = TendencyClassifier((4,), epochs=5, seed=4)
    _fit(a, rng)
    b = TendencyClassifier((4,), seed=99)
    b.load_state_dict(a.state_dict())
    x = _separable(rng, 5, True)
    assert np.array_equal(a.hints(x), b.hints(x))
    with pytest.raises(ValueError, match='takes observations'):
        TendencyClassifier((5,)).load_state_dict(a.state_dict())
