"""Images as ROS users send them (trl_common.ros.convert.image_from_msg): every encoding the learner takes,
padded rows, both byte orders, and a clear refusal of the rest."""
import numpy as np
import pytest
from sensor_msgs.msg import Image

from trl_common.ros.convert import image_from_msg, image_msg
from trl_common.task_types import LEARNER_IMAGES, TaskSpec, learner_image

RNG = np.random.default_rng(0)
RGB = RNG.integers(0, 256, (3, 5, 3), dtype=np.uint8)


def _msg(pixels: np.ndarray, encoding: str, pad: int = 0, big: bool = False) -> Image:
    """An Image of `pixels` (H, W[, C]) as a driver would send it: rows of `pad` extra bytes, big-endian values."""
    arr = pixels.astype(pixels.dtype.newbyteorder('>' if big else '<'))
    rows = arr.reshape(arr.shape[0], -1).view(np.uint8)
    padded = np.concatenate([rows, np.full((rows.shape[0], pad), 0xAB, np.uint8)], axis=1)
    return Image(height=arr.shape[0], width=arr.shape[1], encoding=encoding, is_bigendian=int(big),
                 step=padded.shape[1], data=padded.tobytes())


@pytest.mark.parametrize('pad', [0, 3])
def test_colour_encodings_arrive_as_rgb(pad):
    bgr, alpha = RGB[..., ::-1], RNG.integers(0, 256, (3, 5, 1), dtype=np.uint8)
    for pixels, encoding in ((RGB, 'rgb8'), (bgr, 'bgr8'), (np.concatenate([RGB, alpha], 2), 'rgba8'),
                             (np.concatenate([bgr, alpha], 2), 'bgra8')):
        got = image_from_msg(_msg(np.ascontiguousarray(pixels), encoding, pad))
        assert got.dtype == np.uint8 and got.shape == (3, 5, 3) and np.array_equal(got, RGB), encoding


@pytest.mark.parametrize('big', [False, True])
@pytest.mark.parametrize('pad', [0, 4])
def test_depth_and_grey_in_either_byte_order_and_with_padded_rows(big, pad):
    mm = RNG.integers(0, 60000, (4, 6), dtype=np.uint16)
    depth = image_from_msg(_msg(mm, '16UC1', pad, big))  # depth in mm (REP 118) -> float metres
    assert depth.dtype == np.float32 and np.allclose(depth, mm / 1000.0)
    metres = RNG.random((4, 6), dtype=np.float32) * 5
    assert np.array_equal(image_from_msg(_msg(metres, '32FC1', pad, big)), metres)
    grey16 = RNG.integers(0, 65536, (4, 6), dtype=np.uint16)
    assert np.array_equal(image_from_msg(_msg(grey16, 'mono16', pad, big)), (grey16 >> 8).astype(np.uint8))
    codes = RNG.integers(0, 5, (4, 6), dtype=np.uint8)
    for encoding in ('mono8', '8UC1'):
        assert np.array_equal(image_from_msg(_msg(codes, encoding, pad, big)), codes)
    assert image_from_msg(_msg(metres, '32FC1', pad, big)).dtype.isnative


def test_what_cannot_be_converted_is_refused_naming_it():
    good = _msg(RNG.integers(0, 100, (4, 6), dtype=np.uint16), '16UC1')
    for change, message in ((dict(encoding='yuv422'), "image encoding 'yuv422': cannot convert it; one of "),
                            (dict(step=10), 'step 10 is shorter than a row of 12 bytes'),
                            (dict(data=bytes(good.data)[:-1]), 'needs 48 bytes, has 47'),
                            (dict(step=13, data=bytes(52)), 'step 13 is not a whole number of 2-byte values')):
        bad = Image(height=good.height, width=good.width, encoding=good.encoding, is_bigendian=0,
                    step=good.step, data=bytes(good.data))
        for key, value in change.items():
            setattr(bad, key, value)
        with pytest.raises(ValueError, match=message):
            image_from_msg(bad)
    assert np.array_equal(image_from_msg(image_msg(RGB, 'rgb8')), RGB)  # our own messages, packed


def test_a_task_spec_may_declare_any_convertible_encoding_and_says_what_the_learner_gets():
    assert {learner_image(e) for e in LEARNER_IMAGES} == {'rgb8', 'mono8', '32FC1'}
    spec = TaskSpec('robot', 3, (), (48, 64, 3), 'bgr8', 'rgb8', 100).check()
    assert spec.learner_image == 'rgb8'
    assert TaskSpec('robot', 3, (), (48, 64), '16UC1', 'depth', 100).check().learner_image == '32FC1'
    with pytest.raises(ValueError, match=r'observation_shape \[48, 64\] does not fit bgr8 images'):
        TaskSpec('robot', 3, (), (48, 64), 'bgr8', 'rgb8', 100).check()
    with pytest.raises(ValueError, match="observation_encoding 'depth' for bgra8 images: one of"):
        TaskSpec('robot', 3, (), (48, 64, 3), 'bgra8', 'depth', 100).check()
    with pytest.raises(ValueError, match="image_encoding 'jpeg'"):
        TaskSpec('robot', 3, (), (48, 64, 3), 'jpeg', 'rgb8', 100).check()
