"""The App. D networks: layer sizes per preset, output shapes, clear shape errors."""
import numpy as np
import pytest
import torch
from torch import nn

from trl_learning.networks import NormLSTMCell, PRESETS, build_network, encode_observation, encode_observations


def _convs(model):
    return [(m.out_channels, m.kernel_size[0], m.stride[0]) for m in model.convs if isinstance(m, nn.Conv2d)]


@pytest.mark.parametrize('preset,shape,convs,lstm,fc', [
    ('maze', (5, 9, 9), [(12, 4, 1), (24, 3, 1), (48, 2, 1)], 384, 96),
    ('mario', (3, 13, 16), [(48, 4, 1), (48, 3, 1), (96, 2, 1)], 960, 240),
    ('mujoco', (1, 64, 64), [(12, 4, 1), (24, 3, 1), (48, 2, 1), (48, 2, 1)], 1536, 96),
    ('pick_and_place', (3, 32, 160), [(12, 4, 1), (24, 3, 1), (48, 2, 1), (48, 2, 1), (96, 2, 1)], 480, 96),
])
def test_layers_match_appendix_d(preset, shape, convs, lstm, fc):
    model = build_network(preset, shape, 7)
    assert _convs(model) == convs
    assert model.lstm.hidden_size == lstm and model.fc[0].out_features == fc
    logits, value, (h, c) = model(torch.zeros(2, *shape))
    assert logits.shape == (2, 7) and value.shape == (2,) and h.shape == (2, lstm)


def test_mujoco_presets_pool_to_a_trainable_size():
    sizes = {}
    for preset, shape in (('mujoco', (1, 64, 64)), ('pick_and_place', (3, 32, 160))):
        model = build_network(preset, shape, 8)
        sizes[preset] = (model.lstm.input_size, sum(p.numel() for p in model.parameters()))
        assert sum(isinstance(m, nn.MaxPool2d) for m in model.convs) == 3
    assert sizes['mujoco'][0] == 48 * 6 * 6 and sizes['pick_and_place'][0] == 96 * 1 * 17
    assert sizes['mujoco'][1] < 25_000_000  # without the pools: ~1e9 weights
    assert not any(isinstance(m, nn.MaxPool2d) for m in build_network('maze', (5, 9, 9), 4).convs)


def test_wrong_observation_shape_names_both_shapes():
    model = build_network('maze', (5, 9, 9), 4)
    with pytest.raises(ValueError, match=r'shape \(1, 5, 8, 8\), the network takes \(batch, 5, 9, 9\)'):
        model(torch.zeros(1, 5, 8, 8))


def test_too_small_input_and_unknown_preset():
    with pytest.raises(ValueError, match='too small'):
        build_network('mujoco', (1, 5, 5), 4)
    with pytest.raises(ValueError, match='one of'):
        build_network('atari', (1, 9, 9), 4)


def test_encodings():
    codes = np.array([[0, 1], [3, 4]], dtype=np.uint8)
    x = encode_observation(codes, 'maze_codes')
    assert x.shape == (5, 2, 2) and x[3, 1, 0] == 1.0 and x.sum() == 4
    rgb = np.full((2, 3, 3), 255, dtype=np.uint8)
    assert encode_observation(rgb, 'rgb8').shape == (3, 2, 3) and encode_observation(rgb, 'rgb8').max() == 1.0
    assert encode_observation(np.ones((4, 4), np.float32), 'depth').shape == (1, 4, 4)
    with pytest.raises(ValueError, match=r'expected \(H, W, 3\)'):
        encode_observation(np.zeros((4, 4)), 'rgb8')
    assert set(PRESETS) == {'maze', 'mario', 'mujoco', 'pick_and_place'}


def test_sequence_forward_equals_step_by_step():
    torch.manual_seed(0)
    model = build_network('maze', (5, 9, 9), 4)
    x = torch.rand(6, 5, 9, 9)
    state = (torch.rand(1, 384), torch.rand(1, 384))
    logits, values, final = model.forward_sequence(x, state)
    s = state
    for t in range(6):
        lt, vt, s = model(x[t:t + 1], s)
        assert torch.allclose(lt[0], logits[t], atol=1e-6) and torch.allclose(vt[0], values[t], atol=1e-6)
    assert torch.allclose(s[0], final[0], atol=1e-6)


@pytest.mark.parametrize('preset, shape, norm', [('maze', (5, 9, 9), False), ('mujoco', (1, 64, 64), False),
                                                 ('maze', (5, 9, 9), True)])
def test_lane_replay_equals_each_lanes_step_by_step_passes(preset, shape, norm):
    """forward_lanes (one torch.lstm call for E lanes, input projection batched; with lstm_layer_norm a loop over
    the steps) against T x E batch-1 forward calls through the LSTM cell the worker acts with: logits, values
    and final states."""
    torch.manual_seed(1)
    model = build_network(preset, shape, 4, lstm_layer_norm=norm)
    steps, lanes = 4, 3
    x = torch.rand((steps, lanes) + shape)
    state = (torch.rand(lanes, model.spec.lstm), torch.rand(lanes, model.spec.lstm))
    logits, values, (h, c) = model.forward_lanes(x, state)
    assert logits.shape == (steps, lanes, 4) and values.shape == (steps, lanes)
    for k in range(lanes):
        s = (state[0][k:k + 1], state[1][k:k + 1])
        for t in range(steps):
            lt, vt, s = model(x[t, k:k + 1], s)
            assert torch.allclose(lt[0], logits[t, k], atol=1e-5) and torch.allclose(vt[0], values[t, k], atol=1e-5)
        assert torch.allclose(s[0][0], h[k], atol=1e-5) and torch.allclose(s[1][0], c[k], atol=1e-5)
    with pytest.raises(ValueError, match=r'lane sequences of shape \(4, 5, 9, 9\)'):
        model.forward_lanes(torch.rand(4, 5, 9, 9), state)


@pytest.mark.parametrize('encoding, frame', [
    ('maze_codes', lambda rng: rng.integers(0, 5, (9, 9), dtype=np.uint8)),
    ('rgb8', lambda rng: rng.integers(0, 256, (8, 6, 3), dtype=np.uint8)),
    ('mono8', lambda rng: rng.integers(0, 256, (8, 6), dtype=np.uint8)),
    ('depth', lambda rng: rng.random((8, 6), dtype=np.float32))])
def test_a_batch_of_frames_is_encoded_as_each_frame_alone(encoding, frame):
    rng = np.random.default_rng(0)
    frames = [frame(rng) for _ in range(4)]
    batch = encode_observations(frames, encoding)
    assert batch.dtype == np.float32
    assert np.array_equal(batch, np.stack([encode_observation(f, encoding) for f in frames]))
    with pytest.raises(ValueError, match='no observations'):
        encode_observations([], encoding)


def test_a_batch_of_wrong_frames_is_refused_naming_the_shape():
    with pytest.raises(ValueError, match=r'rgb8 observation of shape \(8, 6\)'):
        encode_observations([np.zeros((8, 6), np.uint8)] * 2, 'rgb8')


def _layer_norm(v):  # Ba et al. 2016 eq. 4, gain 1 and bias 0 (as initialised), eps as torch's
    return (v - v.mean(-1, keepdim=True)) / torch.sqrt(v.var(-1, unbiased=False, keepdim=True) + 1e-5)


def test_the_layer_normalised_lstm_is_ba_et_als_cell():
    """NormLSTMCell against Ba et al. (2016) eq. 20-22 written out: gates from LN(W_x x) + LN(W_h h), the cell
    through LN before its tanh. With the gains and biases as initialised (1 and 0)."""
    torch.manual_seed(2)
    model = build_network('maze', (5, 9, 9), 4, lstm_layer_norm=True)
    cell = model.lstm
    assert isinstance(cell, NormLSTMCell) and not any(isinstance(m, nn.LSTMCell) for m in model.modules())
    x, h, c = torch.rand(3, 432), torch.rand(3, 384), torch.rand(3, 384)
    gates = _layer_norm(x @ cell.ih.weight.T) + _layer_norm(h @ cell.hh.weight.T)
    i, f, g, o = gates.chunk(4, -1)
    c_want = torch.sigmoid(f) * c + torch.sigmoid(i) * torch.tanh(g)
    h_want = torch.sigmoid(o) * torch.tanh(_layer_norm(c_want))
    h_got, c_got = cell(x, (h, c))
    assert torch.allclose(h_got, h_want, atol=1e-5) and torch.allclose(c_got, c_want, atol=1e-5)
    # the gates are centred whatever the weights' scale: a 100 x larger input projection leaves them as they are
    with torch.no_grad():
        cell.ih.weight.mul_(100.0)
    assert torch.allclose(cell(x, (h, c))[0], h_want, atol=1e-3)  # eps against a variance of ~0.1


def test_a_checkpoint_says_whether_its_lstm_is_layer_normalised(tmp_path):
    from trl_learning.a3c import A3C, A3CConfig
    from trl_learning.checkpoint import load_checkpoint, save_checkpoint
    normed = A3C(A3CConfig(workers=1, lstm_layer_norm=True), (5, 9, 9), 4)
    save_checkpoint(tmp_path / 'policy.pt', normed)
    again = A3C(A3CConfig(workers=1, lstm_layer_norm=True, seed=5), (5, 9, 9), 4)
    load_checkpoint(tmp_path / 'policy.pt', again)
    assert all(torch.equal(a, b) for a, b in zip(normed.model.state_dict().values(),
                                                 again.model.state_dict().values()))
    with pytest.raises(ValueError, match=r'checkpoint of network maze without ICM, its LSTM layer-normalised '
                                         r'\(a3c.lstm_layer_norm\) .* this learner is maze without ICM with'):
        load_checkpoint(tmp_path / 'policy.pt', A3C(A3CConfig(workers=1), (5, 9, 9), 4))
