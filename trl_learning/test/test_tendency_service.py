"""The tendency node's decisions without ROS (trl_learning.tendency_service): no hints before the first update,
an update on the curriculum's phase only, a repeated goal answered with the first result, a cancel that keeps the
data, tendency.pt with the earlier weights, and the rollback when a resumed curriculum redoes a phase."""
import logging

import numpy as np
import pytest
import torch

from trl_learning.tendency import TendencyClassifier
from trl_learning.tendency_service import TendencyService

SHAPE = (1, 4, 4)


def _service(path=None):
    classifier = TendencyClassifier(SHAPE, 'centered', 1e-2, 3, seed=0)
    return TendencyService(classifier, 'centered', path, True, logging.getLogger('test'))


def _episodes(n=4):
    rng = np.random.default_rng(0)
    return [(rng.random((5,) + SHAPE).astype(np.float32), i % 2 == 0) for i in range(n)]


def test_hints_are_zero_until_the_first_update_then_come_from_the_model(tmp_path):
    svc = _service(tmp_path / 'tendency.pt')
    batch = _episodes(1)[0][0]
    assert not svc.hints(batch)[1].any()
    svc.on_status(1, 'training')
    assert svc.submit(1, _episodes()) == 20
    result = svc.train(1)
    assert result.success and result.samples == 20 and result.held == 20
    probs, hints = svc.hints(batch)
    assert np.allclose(hints, 2 * probs - 1) and hints.any()  # 'centered': T = 2p - 1
    assert svc.train(1) is result  # a repeated goal: the same answer, no second update
    assert svc.classifier.updates == 1


def test_the_curriculum_decides_which_phase_is_taken_and_a_refused_goal_trains_nothing():
    svc = _service()
    svc.on_status(2, 'training')
    with pytest.raises(ValueError):
        svc.submit(5, _episodes())          # a far-future phase
    assert svc.train(2).outcome == 'aborted'  # nothing held for it
    assert svc.classifier.updates == 0 and svc.gate.trained_phase == 0


def test_a_canceled_update_keeps_its_data_and_a_retry_trains_on_it():
    svc = _service()
    svc.on_status(1, 'training')
    svc.submit(1, _episodes())
    canceled = svc.train(1, on_epoch=lambda epoch, epochs, loss: False)
    assert canceled.outcome == 'canceled' and svc.classifier.held_observations == 20
    assert svc.train(1).success and svc.classifier.updates == 1


def test_a_resumed_curriculum_that_redoes_a_phase_rolls_the_model_back(tmp_path):
    path = tmp_path / 'tendency.pt'
    svc = _service(path)
    for phase in (1, 2):
        svc.on_status(phase, 'training')
        svc.submit(phase, _episodes())
        assert svc.train(phase).success
    after_1 = {k: v.clone() for k, v in svc.previous[1]['net'].items()}
    after_2 = {k: v.clone() for k, v in svc.classifier.state_dict()['net'].items()}
    assert any(not torch.equal(after_1[k], after_2[k]) for k in after_1)  # phase 2's update changed them
    saved = torch.load(path, weights_only=True)
    assert saved['trained_phase'] == 2 and saved['previous_phase'] == 1
    # a new process after a kill: the curriculum saved phase 1 only and trains phase 2 again
    again = _service(path)
    again.load()
    assert again.gate.trained_phase == 2
    again.on_status(2, 'training')
    assert again.gate.trained_phase == 1
    now = again.classifier.state_dict()
    assert now['updates'] == 1 and all(torch.equal(now['net'][k], v) for k, v in after_1.items())
    assert torch.load(path, weights_only=True)['trained_phase'] == 1
    (tmp_path / 'bad.pt').write_bytes(b'garbage')
    with pytest.raises(ValueError, match='bad.pt: cannot load the tendency model'):
        _service(tmp_path / 'bad.pt').load()
