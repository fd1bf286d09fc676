"""The task registry (trl_sim.tasks): every entry makes its task, whose spec is consistent and says what the task
object does; its goal is a state the task takes back; its shipped keyframes load; unknown names list the known."""
import numpy as np
import pytest

from trl_sim import tasks

NAMES = ['maze7', 'maze40', 'maze100', 'grasp', 'conveyance', 'pick_and_place', 'mario']


@pytest.fixture(scope='module', params=NAMES)
def task(request):
    return tasks.make_task(request.param, seed=0)


def test_every_registered_task_is_covered_here():
    assert {tasks.entry_for(n)[0].name for n in NAMES} == set(tasks.REGISTRY)


def test_the_spec_says_what_the_task_does(task):
    spec = task.spec()
    assert spec.name == task.name and spec.max_steps == task.max_steps
    obs = task.reset(0)
    assert tuple(obs.shape) == spec.observation_shape
    assert {'mono8': np.uint8, 'rgb8': np.uint8, '32FC1': np.float32}[spec.image_encoding] == obs.dtype
    for action in range(spec.num_actions):
        task.step(action)
    with pytest.raises(ValueError, match='out of range'):
        task.step(spec.num_actions)
    assert spec.observation_encoding == ('maze_codes' if task.name.startswith(('maze', 'mario')) else
                                         {'rgb8': 'rgb8', '32FC1': 'depth'}[spec.image_encoding])


def test_the_goal_is_a_state_the_task_takes_back_and_keyframes_load(task):
    goal = tasks.goal_of(task)
    task.set_state(goal)
    assert np.allclose(task.get_state().vector(), goal.vector(), atol=1e-6)
    if task.name in ('maze7', 'maze40'):  # keyframes are shipped for maze100 and the MuJoCo tasks only
        with pytest.raises(ValueError, match='cannot read keyframe'):
            tasks.shipped_keyframes(task)
        return
    named = tasks.shipped_keyframes(task)
    assert named and all(isinstance(name, str) for name, _ in named)


def test_names_make_the_right_task_and_an_unknown_one_lists_the_known():
    assert tasks.make_task('maze9', seed=1).n == 9 and tasks.make_task('maze9', seed=1, max_steps=5).max_steps == 5
    assert tasks.make_task('grasp', max_steps=7).max_steps == 7
    with pytest.raises(ValueError, match=r"unknown task 'mazy'; known tasks: maze7, maze40, maze100, mazeN"):
        tasks.make_task('mazy')
    with pytest.raises(ValueError, match='a maze needs N >= 3'):
        tasks.make_task('maze2')
    with pytest.raises(ValueError, match='registered twice'):
        tasks.register(tasks.REGISTRY['grasp'])
    assert tasks.make_task('mario').level == '1-1' and tasks.make_task('mario2-1').level == '2-1'
    with pytest.raises(ValueError, match="unknown task 'mario1'"):
        tasks.make_task('mario1')
