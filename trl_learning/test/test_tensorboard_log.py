"""TensorBoard scalars of a run (trl_learning.tensorboard_log), written by a real PolicyRun and read back with
tensorboard's own event reader: each episode's scalars at its env-step count, the task-start curve's points, the
recent rate; a resumed run appends. Without the tensorboard package: a ValueError naming the parameter."""
import logging

import pytest

from trl_learning.a3c import EpisodeOutcome
from trl_learning.task_start_eval import CurvePoint


def _scalars(log_dir):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
    events = EventAccumulator(str(log_dir))
    events.Reload()
    return {tag: [(e.step, e.value) for e in events.Scalars(tag)] for tag in events.Tags()['scalars']}


def test_episodes_and_task_start_evaluations_are_written_and_read_back(tmp_path):
    from trl_learning.a3c import A3C, A3CConfig
    from trl_learning.policy_run import PolicyRun
    a3c = A3C(A3CConfig(workers=1), (5, 9, 9), 4)
    run = PolicyRun(a3c, tmp_path, 'trl', 10, logging.getLogger('t'), tensorboard=True)
    for i in range(4):
        run.on_outcome(EpisodeOutcome(0, i, i % 2 == 1, 10 + i, float(i % 2), 0.5 * i, 100 * (i + 1),
                                      wall_time=1000.0 + i, hinted_steps=5, phase_index=2 + i // 2,
                                      policy_loss=0.1 * i, value_loss=0.2, entropy=1.3))
    run.on_task_start(CurvePoint(1003.0, 400, 10, 7, 0.7, 33.0))  # no progress measure: no progress scalar
    run.on_task_start(CurvePoint(1004.0, 800, 10, 8, 0.8, 30.0, 0.45))
    run.tensorboard.close()
    got = _scalars(tmp_path / 'tensorboard')
    assert got['episode/success'] == [(100, 0.0), (200, 1.0), (300, 0.0), (400, 1.0)]
    assert [s for s, _ in got['episode/task_return']] == [100, 200, 300, 400]
    assert got['curriculum/phase'][-1] == (400, 3.0) and got['episode/length'][0] == (100, 10.0)
    assert got['episode/hint_rate'][0][1] == pytest.approx(0.5)
    assert got['loss/policy'][-1][1] == pytest.approx(0.3) and got['loss/entropy'][0][1] == pytest.approx(1.3)
    assert got['eval/task_start_success'] == [(400, pytest.approx(0.7)), (800, pytest.approx(0.8))]
    assert got['eval/task_start_progress'] == [(800, pytest.approx(0.45))]
    assert got['time/env_steps_per_s'][-1] == (400, pytest.approx(100.0))  # 300 steps in 3 s


def test_a_curious_learners_episodes_add_the_icm_losses(tmp_path):
    """loss/icm_inverse and loss/icm_forward: written for an episode that carries them (a3c.curiosity), not for
    one without (None: a learner without ICM)."""
    from trl_learning.a3c import A3C, A3CConfig
    from trl_learning.policy_run import PolicyRun
    run = PolicyRun(A3C(A3CConfig(workers=1), (5, 9, 9), 4), tmp_path, 'trl', 10, logging.getLogger('t'),
                    tensorboard=True)
    run.on_outcome(EpisodeOutcome(0, 0, False, 14, 0.0, 0.0, 100, wall_time=1000.0))
    run.on_outcome(EpisodeOutcome(0, 1, False, 14, 0.0, 0.0, 200, wall_time=1001.0, icm_inverse_loss=1.2,
                                  icm_forward_loss=0.05))
    run.tensorboard.close()
    got = _scalars(tmp_path / 'tensorboard')
    assert got['loss/icm_inverse'] == [(200, pytest.approx(1.2))]
    assert got['loss/icm_forward'] == [(200, pytest.approx(0.05))]
    assert [s for s, _ in got['loss/policy']] == [100, 200]


def test_without_the_package_the_error_names_the_parameter(tmp_path, monkeypatch):
    import builtins
    real = builtins.__import__

    def no_tensorboard(name, *args, **kwargs):
        if name == 'torch.utils.tensorboard':
            raise ImportError('No module named tensorboard')
        return real(name, *args, **kwargs)
    monkeypatch.setattr(builtins, '__import__', no_tensorboard)
    from trl_learning.tensorboard_log import TensorBoardLog
    with pytest.raises(ValueError, match='parameter tensorboard = true: No module named tensorboard'):
        TensorBoardLog(tmp_path / 'tb')
