"""Eq. 3 with the revisit rule: r = lambda T(s) + r_f, and no tendency term on a revisited state."""
import numpy as np
import pytest

from trl_learning.hybrid_reward import HybridReward
from trl_learning.trl_config import TRLConfig


def _obs(*cells):
    return np.eye(4, dtype=np.float32)[list(cells)]


def test_terms_follow_eq_3():
    hints = np.array([0.5, -0.5, 1.0])
    shaper = HybridReward(TRLConfig(), max_episode_steps=50, hint_fn=lambda obs: hints)
    terms = shaper.shape(_obs(1, 2, 3), [0.0, 0.0, 1.0])
    assert terms.task.tolist() == [0.0, 0.0, 1.0]
    assert terms.tendency == pytest.approx([5e-4, -5e-4, 1e-3])
    assert terms.total == pytest.approx([5e-4, -5e-4, 1.001])


def test_a_revisited_state_earns_no_tendency():
    shaper = HybridReward(TRLConfig(), max_episode_steps=50, hint_fn=lambda obs: np.ones(len(obs)))
    shaper.start_episode(_obs(0)[0])
    terms = shaper.shape(_obs(1, 0, 2, 1), np.zeros(4))  # 0 and 1 come back within d = 10 frames
    assert terms.revisited.tolist() == [False, True, False, True]
    assert terms.tendency == pytest.approx([1e-3, 0.0, 1e-3, 0.0])


@pytest.mark.parametrize('rule,expected', [('zero', [-1e-3, 0.0, 1e-3, 0.0, 0.0]),
                                           ('penalty', [-1e-3, -1e-3, 1e-3, 0.0, -1e-3])])
def test_a_revisited_state_keeps_only_its_penalty_under_revisited_tendency_penalty(rule, expected):
    """Standing still in front of an unfavourable state: 'zero' (the paper's) pays it 0 for what moving on would
    cost; 'penalty' keeps the negative hint there and still pays nothing for a favourable revisit."""
    hints = np.array([-1.0, -1.0, 1.0, 1.0, -1.0])
    shaper = HybridReward(TRLConfig(revisited_tendency=rule), max_episode_steps=50, hint_fn=lambda obs: hints)
    shaper.start_episode(_obs(0)[0])
    terms = shaper.shape(_obs(1, 1, 2, 2, 1), np.zeros(5))
    assert terms.revisited.tolist() == [False, True, False, True, True]
    assert terms.tendency == pytest.approx(expected)


def test_revisited_tendency_out_of_range_names_its_values():
    with pytest.raises(ValueError, match="revisited_tendency.*zero.*penalty"):
        TRLConfig(revisited_tendency='half').validate()


def test_a_revisited_state_keeps_its_task_reward():
    shaper = HybridReward(TRLConfig(tendency_scale=0.5), max_episode_steps=50, hint_fn=lambda obs: np.ones(len(obs)))
    shaper.start_episode(_obs(0)[0])
    terms = shaper.shape(_obs(1, 0), [0.25, 1.0])   # 0 is the reset frame: a revisit, but r_f is not a hint
    assert terms.revisited.tolist() == [False, True]
    assert terms.task.tolist() == [0.25, 1.0] and terms.total == pytest.approx([0.75, 1.0])


def test_the_window_spans_rollout_segments_of_one_episode():
    shaper = HybridReward(TRLConfig(), max_episode_steps=50, hint_fn=lambda obs: np.ones(len(obs)))
    shaper.start_episode()
    shaper.shape(_obs(1), [0.0])
    assert shaper.shape(_obs(1), [0.0]).revisited.tolist() == [True]
    shaper.start_episode()
    assert shaper.shape(_obs(1), [0.0]).revisited.tolist() == [False]


@pytest.mark.parametrize('variant', ['rcg', 'plain'])
def test_baselines_get_no_tendency_term(variant):
    def never(obs):
        raise AssertionError('hint_fn called for a baseline')
    shaper = HybridReward(TRLConfig(variant=variant), max_episode_steps=50, hint_fn=never)
    terms = shaper.shape(_obs(1, 2), [0.0, 1.0])
    assert terms.tendency.tolist() == [0.0, 0.0] and terms.total.tolist() == [0.0, 1.0]


def test_bad_input():
    with pytest.raises(ValueError, match='give a hint_fn'):
        HybridReward(TRLConfig(), max_episode_steps=50)
    shaper = HybridReward(TRLConfig(), max_episode_steps=50, hint_fn=lambda obs: np.ones(1))
    with pytest.raises(ValueError, match='2 observations for 3 task rewards'):
        shaper.shape(_obs(1, 2), [0, 0, 0])
    with pytest.raises(ValueError, match='hint_fn gave'):
        shaper.shape(_obs(1, 2), [0, 0])
    with pytest.raises(ValueError, match='tendency_scale'):
        HybridReward(TRLConfig(tendency_scale=-1), max_episode_steps=50, hint_fn=lambda o: o)


def test_maze_views_are_compared_one_hot_so_moving_is_not_a_revisit():
    from trl_sim.maze import Maze
    maze = Maze(7, max_steps=100, layout_seed=3)
    first = maze.reset()
    cfg = TRLConfig()
    for action in range(4):  # the first move that is not blocked by a wall
        maze.reset()
        moved = maze.step(action).observation
        if moved.tolist() != first.tolist():
            break
    views = [first, moved]
    assert views[0].tolist() != views[1].tolist()
    # as grey levels (codes / 255) two different views look alike: everything would be a revisit
    grey = HybridReward(cfg, 100, lambda o: np.ones(len(o)))
    grey.start_episode(views[0])
    assert grey.shape(views[1:], [0.0]).revisited.all()
    coded = HybridReward(cfg, 100, lambda o: np.ones(len(o)), observation_encoding='maze_codes')
    coded.start_episode(views[0])
    terms = coded.shape([views[1], views[1]], [0.0, 0.0])
    assert terms.revisited.tolist() == [False, True]  # a new view earns the hint; staying put does not
    assert terms.tendency.tolist() == [cfg.tendency_scale, 0.0]
