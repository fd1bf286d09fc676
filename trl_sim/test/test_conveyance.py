"""The conveyance task (paper App. C.4): physics, reward, reset-to-state, bad input, speed-free checks."""
import math

import numpy as np
import pytest

from trl_sim.conveyance import Conveyance, basket_centre, solve


@pytest.fixture(scope='module')
def task():
    return Conveyance()


@pytest.mark.parametrize('seed', range(4))
def test_scripted_solver_drops_the_ball_into_the_green_basket(task, seed):
    task.reset(seed=seed)
    results = solve(task)
    assert results[-1].terminated and results[-1].reward_terms == {'task': 1.0}
    assert task.ball_basket() == task.green
    assert all(r.reward == 0.0 for r in results[:-1])


def test_a_red_basket_ends_the_episode_without_reward(task):
    task.reset(seed=1)
    red = (task.green + 1) % 4
    x, y = basket_centre(red)
    task.set_state(task.state_with({}, {'ball': [x, y, 0.2, 1, 0, 0, 0]}, {}))
    for _ in range(30):
        step = task.step(7)
        if step.terminated:
            break
    assert step.terminated and step.reward == 0.0


def test_observation_is_64x64_rgb_and_the_green_basket_shows(task):
    obs = task.reset(seed=2)
    assert obs.shape == (64, 64, 3) and obs.dtype == np.uint8
    x, y = basket_centre(task.green)
    view = task.set_state(task.state_with({'crane_x': x, 'crane_y': y, 'crane_z': -0.3},
                                          {}, {'target_x': x, 'target_y': y, 'target_z': -0.3}))
    greenish = (view[..., 1] > 150) & (view[..., 0] < 100)
    assert greenish.mean() > 0.05  # looking down into the green basket


def _with(task, **changes):
    s = task.get_state()
    for field, value in changes.items():
        setattr(s, field, value)
    return s


@pytest.mark.parametrize('change,needle', [
    (dict(joint_positions=[0.0] * 5), '6 joint names but 5 positions'),
    (dict(joint_names=['crane_x', 'crane_y', 'crane_z', 'finger_0_joint', 'finger_1_joint', 'thumb']),
     "unknown joint ['thumb']"),
    (dict(joint_positions=[math.nan] + [0.0] * 5), 'not a finite number'),
    (dict(joint_positions=[5.0] + [0.0] * 5), 'joint crane_x = 5.0000 outside its range'),
    (dict(object_poses=[[0, 0, 0.04, 2, 0, 0, 0]]), 'not a unit quaternion'),
    (dict(joint_positions=[0.0, 0.0, 0.0, -0.02, 0.0, 0.0]), 'finger_0_joint = -0.0200 outside its range'),
    (dict(object_poses=[[0, 0, math.inf, 1, 0, 0, 0]]), 'holds NaN or inf'),
    (dict(object_names=['cube']), "unknown object ['cube']"),
])
def test_bad_states_are_refused_and_change_nothing(task, change, needle):
    task.reset(seed=4)
    task.step(0)
    before, obs = task.get_state(), task.observe()
    with pytest.raises(ValueError) as err:
        task.set_state(_with(task, **change))
    assert needle in str(err.value)
    assert task.get_state() == before and np.array_equal(task.observe(), obs)


@pytest.mark.parametrize('extra,value,needle', [('green_basket', 7.0, 'green_basket = 7.0'),
                                                ('grip', 0.5, 'grip = 0.5'),
                                                ('target_z', 3.0, 'target_z = 3.0 outside')])
def test_bad_extras_are_refused(task, extra, value, needle):
    task.reset(seed=5)
    s = task.get_state()
    s.extra_values[s.extra_names.index(extra)] = value
    with pytest.raises(ValueError, match=needle):
        task.set_state(s)


def test_bad_action_is_refused(task):
    with pytest.raises(ValueError, match=r'action 8 out of range \[0, 8\)'):
        task.step(8)


def test_shipped_keyframes_load_and_are_real_states():
    from trl_sim.keyframe_files import load_keyframes
    task = Conveyance()
    frames = load_keyframes(task)
    assert [n for n, _ in frames] == ['above the ball', 'fingers around the ball', 'ball lifted',
                                      'carrying to the green basket', 'over the green basket']
    task.set_state(frames[-1][1])  # ball held over the green basket: one release away from success
    results = solve(task, budget=60)
    assert results[-1].reward == 1.0


def test_bad_keyframe_files_name_the_problem(tmp_path):
    from trl_sim.keyframe_files import load_keyframes
    task = Conveyance()
    bad = tmp_path / 'k.yaml'
    for text, needle in (('[]', 'non-empty list'),
                         ('- {name: a, joints: {crane_x: 9.0}}',
                          r'keyframe 0 \(a\): state: joint crane_x = 9.0000 outside'),
                         ('- {name: a, wings: 2}', 'must be a mapping'), (': :', 'cannot read')):
        bad.write_text(text)
        with pytest.raises(ValueError, match=needle):
            load_keyframes(task, bad)
