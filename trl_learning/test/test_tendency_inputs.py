"""The tendency node's request frames, checked and laid out for the classifier without ROS
(trl_learning.tendency_inputs): each refusal names the frame and the problem; layouts per encoding."""
import numpy as np
import pytest

from trl_learning.tendency_inputs import ClassifierInputs


def frames(*arrays, encoding='mono8'):
    return [(encoding, lambda a=a: a) for a in arrays]


def test_maze_codes_become_five_one_hot_channels():
    inputs = ClassifierInputs([3, 3], 'mono8', 'maze_codes', 10)
    codes = np.array([[0, 1, 2], [3, 4, 0], [1, 1, 1]], np.uint8)
    batch = inputs.batch(frames(codes, codes))
    assert inputs.net_shape == (5, 3, 3) and batch.shape == (2, 5, 3, 3)
    assert np.array_equal(batch[0].argmax(0), codes) and batch[0].sum() == 9


def test_rgb_frames_are_channels_first():
    inputs = ClassifierInputs([4, 6, 3], 'rgb8', 'rgb8', 10)
    img = np.random.default_rng(0).integers(0, 256, (4, 6, 3), dtype=np.uint8)
    batch = inputs.batch(frames(img, encoding='rgb8'))
    assert inputs.net_shape == (3, 4, 6) and np.array_equal(batch[0], img.transpose(2, 0, 1))


def test_bad_frames_are_refused_naming_the_frame():
    inputs = ClassifierInputs([3, 3], 'mono8', 'maze_codes', 4)
    good = np.zeros((3, 3), np.uint8)
    with pytest.raises(ValueError, match=r"observation 1: encoding 'rgb8', this node takes 'mono8'"):
        inputs.batch(frames(good) + frames(good, encoding='rgb8'))
    with pytest.raises(ValueError, match=r'observation 0: image of shape \(3, 4\), this node takes \(3, 3\)'):
        inputs.batch(frames(np.zeros((3, 4), np.uint8)))
    with pytest.raises(ValueError, match='observation 1: Maze code 5, codes are 0..4'):
        inputs.batch(frames(good, good + 5))

    def broken():
        raise ValueError('data of 3 bytes for a 3 x 3 mono8 image')
    with pytest.raises(ValueError, match='observation 0: data of 3 bytes'):
        inputs.batch([('mono8', broken)])
    with pytest.raises(ValueError, match=r'5 observations in one request: at most 4 \(max_request_observations\)'):
        inputs.batch(frames(*[good] * 5))
    with pytest.raises(ValueError, match='no observations in the request'):
        inputs.batch([])
    with pytest.raises(ValueError, match=r"encoding 'x{80}', this"):  # a hostile name is cut short
        inputs.batch(frames(good, encoding='x' * 10_000))
