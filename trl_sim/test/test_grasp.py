"""The grasping task (paper App. C.3): UR5e kinematics, the scripted grasp, depth images, bad input."""
import math

import numpy as np
import pytest

from trl_sim.grasp import ARM, HOME, Grasp, solve


@pytest.fixture(scope='module')
def task():
    return Grasp()


def test_arm_has_ur5e_joint_names_and_limits(task):
    ranges = {n: tuple(task.model.jnt_range[task.model.joint(n).id]) for n in ARM}
    assert list(ranges) == ['shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint', 'wrist_1_joint',
                            'wrist_2_joint', 'wrist_3_joint']
    assert ranges['elbow_joint'] == pytest.approx((-3.1415, 3.1415))
    assert all(ranges[n] == pytest.approx((-6.28319, 6.28319)) for n in ARM if n != 'elbow_joint')


def test_home_pose_puts_the_tool_where_ur5e_kinematics_say(task):
    # UR5e: upper arm 0.425 m, forearm 0.392 m, shoulder height 0.163 m, tool pointing down at "home"
    task.reset(seed=0)
    task.set_state(task.state_with(dict(zip(ARM, HOME)), {}, {'target_x': 0.4919, 'target_y': 0.1333,
                                                              'target_z': 0.3879}))
    tcp = task.data.site('tcp')
    assert tcp.xmat.reshape(3, 3)[:, 2] == pytest.approx([0, 0, -1], abs=1e-4)
    assert tcp.xpos == pytest.approx([0.4919, 0.1333, 0.3879], abs=2e-3)


@pytest.mark.parametrize('seed', range(4))
def test_scripted_solver_lifts_the_cube(task, seed):
    task.reset(seed=seed)
    results = solve(task)
    assert results[-1].terminated and results[-1].reward_terms == {'task': 1.0}
    assert task.data.body('cube').xpos[2] > 0.045
    assert all(r.reward == 0.0 for r in results[:-1])


def test_moves_follow_the_cartesian_axes(task):
    task.reset(seed=5)
    start = task.data.site('tcp').xpos.copy()
    for _ in range(5):
        task.step(0)  # +x
    for _ in range(10):
        task.step(5 if task.target[2] > 0.2 else 4)  # hold height roughly (clip-safe)
    moved = task.data.site('tcp').xpos - start
    assert moved[0] > 0.08 and abs(moved[1]) < 0.01


def test_depth_image_is_in_metres(task):
    task.reset(seed=6)
    tcp_height = task.data.site('tcp').xpos[2]
    depth = task.observe()
    assert depth.dtype == np.float32 and depth.shape == (64, 64)
    # the camera sits ~10 cm above the TCP looking down: the plane is roughly tcp height + 0.1 m away
    assert np.median(depth) == pytest.approx(tcp_height + 0.1, abs=0.08)


@pytest.mark.parametrize('change,needle', [
    ({'joint_positions': [0.0] * 7}, '8 joint names but 7 positions'),
    ({'joint_positions': [math.nan] + [0.0] * 7}, 'not a finite number'),
    ({'joint_positions': [0.0, 0.0, 4.0] + [0.0] * 5}, 'joint elbow_joint = 4.0000 outside its range'),
    ({'object_names': ['ball']}, "unknown object ['ball']"),
])
def test_bad_states_are_refused_and_change_nothing(task, change, needle):
    task.reset(seed=4)
    task.step(0)
    before, obs = task.get_state(), task.observe()
    bad = task.get_state()
    for field, value in change.items():
        setattr(bad, field, value)
    with pytest.raises(ValueError) as err:
        task.set_state(bad)
    assert needle in str(err.value)
    assert task.get_state() == before and np.array_equal(task.observe(), obs)


def test_target_outside_the_workspace_is_refused(task):
    task.reset(seed=4)
    s = task.get_state()
    s.extra_values[s.extra_names.index('target_z')] = 2.0
    with pytest.raises(ValueError, match='target_z = 2.0 outside'):
        task.set_state(s)


def test_shipped_keyframes_load_and_are_real_states():
    from trl_sim.keyframe_files import load_keyframes
    task = Grasp()
    frames = load_keyframes(task)
    assert [n for n, _ in frames] == ['start above the plane', 'above the cube', 'fingers around the cube',
                                      'lifting', 'cube lifted']
    task.set_state(frames[2][1])  # jaws around the cube: grasp and lift from there
    assert solve(task, budget=60)[-1].reward == 1.0
