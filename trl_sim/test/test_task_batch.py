"""TaskBatch: E MuJoCo tasks stepped together with their views drawn in one GL context give each task's own
observations; its lanes keep their own state, and a lane with no step in a round is not stepped."""
import numpy as np
import pytest

from trl_sim.task_batch import TaskBatch
from trl_sim.tasks import make_task

TASKS = ['grasp', 'conveyance', 'pick_and_place']
E = 3


def actions_for(task, rng, n):
    return [int(a) for a in rng.integers(task.action_spec.num_actions, size=n)]


@pytest.mark.parametrize('name', TASKS)
def test_batch_observations_equal_each_tasks_own_bit_for_bit(name):
    batch = TaskBatch([make_task(name, seed=i) for i in range(E)])
    twins = [make_task(name, seed=i) for i in range(E)]  # the same tasks, stepped alone
    rng = np.random.default_rng(0)
    for _ in range(4):
        actions = [actions_for(t, rng, 1)[0] for t in twins]
        steps = batch.step_all(actions)
        for i, (step, twin) in enumerate(zip(steps, twins)):
            alone = twin.step(actions[i])
            assert np.array_equal(step.observation, alone.observation), f'{name} lane {i}'
            assert step.observation.dtype == alone.observation.dtype
            assert np.array_equal(step.observation, batch.tasks[i].observe())
            assert (step.reward_terms, step.terminated, step.truncated) == (alone.reward_terms, alone.terminated,
                                                                            alone.truncated)
    assert batch.steps == 4 * E and 'steps/s' in batch.profile_summary()


@pytest.mark.parametrize('name', ['grasp', 'conveyance'])
def test_one_read_mode_is_within_a_rounding_step(name):
    batch = TaskBatch([make_task(name, seed=i) for i in range(E)], one_read=True)
    for step, task in zip(batch.step_all([1] * E), batch.tasks):
        diff = np.abs(step.observation.astype(np.float64) - task.observe()).max()
        assert diff <= (1e-4 if name == 'grasp' else 1), diff  # m of depth, or one level of 255


def test_lanes_keep_independent_state():
    batch = TaskBatch([make_task('conveyance', seed=i) for i in range(E)])
    lane0, lane1, lane2 = batch.lanes
    before = [lane.get_state() for lane in batch.lanes]
    for _ in range(3):
        lane0.step(0)  # +x
    assert lane0.get_state() != before[0]
    assert lane1.get_state() == before[1] and lane2.get_state() == before[2]
    obs = lane2.set_state(before[0])  # lane 2 takes lane 0's old state: lane 0 keeps its own
    assert lane2.get_state() == before[0] and lane0.get_state() != before[0]
    assert np.array_equal(obs, make_task('conveyance', seed=0).observe())
    assert lane1.get_state() == before[1]
    assert np.array_equal(lane1.observe(), make_task('conveyance', seed=1).observe())


def test_a_lane_that_skips_a_round_is_not_stepped_and_the_others_are():
    batch = TaskBatch([make_task('pick_and_place', seed=i) for i in range(E)])
    twins = [make_task('pick_and_place', seed=i) for i in range(E)]
    skipped = batch.lanes[1].get_state()
    for _ in range(2):
        batch.lanes[0].step_async(2)
        batch.lanes[2].step_async(0)
        late = batch.lanes[2].step_wait()  # any order of step_wait
        early = batch.lanes[0].step_wait()
        assert np.array_equal(early.observation, twins[0].step(2).observation)
        assert np.array_equal(late.observation, twins[2].step(0).observation)
    assert batch.lanes[1].get_state() == skipped
    assert batch.lanes[0].get_state() == twins[0].get_state() and batch.lanes[2].get_state() == twins[2].get_state()
    assert batch.steps == 4 and batch.render_calls == 2
    assert batch.step_all([None, 3, None])[::2] == [None, None]


def test_a_refused_step_is_raised_by_its_own_lane_only():
    batch = TaskBatch([make_task('grasp', seed=i) for i in range(2)])
    batch.lanes[0].step_async(99)
    batch.lanes[1].step_async(4)
    with pytest.raises(ValueError, match='99'):
        batch.lanes[0].step_wait()
    assert batch.lanes[1].step_wait().observation.shape == (64, 64)
    with pytest.raises(RuntimeError, match='without step_async'):
        batch.lanes[1].step_wait()
    batch.lanes[1].step_async(4)
    with pytest.raises(RuntimeError, match='in flight'):
        batch.lanes[1].reset()
