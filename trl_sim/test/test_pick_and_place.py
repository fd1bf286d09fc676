"""Pick-and-place (paper App. C.5): the magnet lifts the top plate under it and drops it, the stack oracle,
moves along the heading, the scripted solver and the 14 shipped keyframes."""
import numpy as np
import pytest

from trl_sim.pick_and_place import CARRY_HEIGHT, PLATE_HALF, PickAndPlace, solve


@pytest.fixture
def task():
    t = PickAndPlace()
    t.reset(seed=0)
    return t


def _place(task, agent, plates, held=-1.0):
    x, y, yaw = agent
    return task.set_state(task.state_with({'agent_x': x, 'agent_y': y, 'agent_yaw': yaw},
                                          {f'plate_{i}': [px, py, pz, 1, 0, 0, 0] for i, (px, py, pz) in
                                           enumerate(plates)},
                                          {'target_x': x, 'target_y': y, 'target_yaw': yaw, 'held': held}))


def test_magnet_lifts_the_top_plate_under_it_and_drops_it(task):
    # plate 1 lies on plate 0 at (0.15, 0): right under the magnet of an agent at the origin facing +x
    _place(task, (0, 0, 0), [(0.15, 0, PLATE_HALF), (0.15, 0, 3 * PLATE_HALF), (0.8, 0.8, PLATE_HALF)])
    for _ in range(5):
        task.step(5)  # settle
    task.step(4)
    assert task.held == 1
    for _ in range(10):
        task.step(4)  # holding: "magnet on" again is a no-op
    assert task.data.body('plate_1').xpos[2] == pytest.approx(CARRY_HEIGHT, abs=0.01)
    assert task.data.body('plate_0').xpos[2] == pytest.approx(PLATE_HALF, abs=0.002)  # only the top plate
    task.step(5)
    for _ in range(20):
        task.step(5)
    assert task.held == -1 and task.data.body('plate_1').xpos[2] < 4 * PLATE_HALF


def test_magnet_far_from_every_plate_picks_nothing(task):
    _place(task, (0, 0, 0), [(0.6, 0, PLATE_HALF), (-0.6, 0, PLATE_HALF), (0, 0.6, PLATE_HALF)])
    task.step(4)
    assert task.held == -1


def test_three_plates_in_one_stack_end_the_episode_with_reward(task):
    _place(task, (0.8, 0.8, 0), [(0, 0, PLATE_HALF), (0.01, 0, 3 * PLATE_HALF), (0, 0.01, 5 * PLATE_HALF)])
    step = task.step(5)
    assert step.terminated and step.reward == 1.0


def test_scattered_plates_are_not_a_stack(task):
    _place(task, (0.8, 0.8, 0), [(0, 0, PLATE_HALF), (0.2, 0, PLATE_HALF), (0, 0.01, 3 * PLATE_HALF)])
    step = task.step(5)
    assert not step.terminated and step.reward == 0.0


def test_forward_moves_along_the_heading(task):
    _place(task, (0, 0, np.pi / 2), [(0.9, 0.9, PLATE_HALF), (-0.9, 0.9, PLATE_HALF), (0.9, -0.9, PLATE_HALF)])
    for _ in range(20):
        task.step(2)
    x, y = task.data.qpos[task._joint_adr[0]], task.data.qpos[task._joint_adr[1]]
    assert y > 0.4 and abs(x) < 0.02


def test_bad_held_index_is_refused(task):
    s = task.get_state()
    s.extra_values[s.extra_names.index('held')] = 3.0
    with pytest.raises(ValueError, match='held = 3.0'):
        task.set_state(s)


@pytest.mark.parametrize('seed', range(4))
def test_scripted_solver_stacks_all_plates(seed):
    task = PickAndPlace()
    task.reset(seed=seed)
    results = solve(task)
    assert results[-1].terminated and results[-1].reward_terms == {'task': 1.0}
    assert all(r.reward == 0.0 for r in results[:-1])


def test_shipped_keyframes_load_and_are_real_states():
    from trl_sim.keyframe_files import load_keyframes
    task = PickAndPlace()
    frames = load_keyframes(task)
    assert len(frames) == 14  # as many as the paper used
    task.set_state(frames[-2][1])  # near the end of a solved run: finishing from there is short
    assert solve(task, budget=300)[-1].reward == 1.0
