"""MuJoCo set_state refuses what the physics cannot take (trl_sim.state_checks): every kind of bad state, on every
MuJoCo task, raises ValueError naming the field and leaves the simulation bit for bit as it was; what the tasks'
own simulation produces, and near-misses within the documented tolerances, are taken."""
import copy
import math
import re

import mujoco
import numpy as np
import pytest

from trl_sim import state_checks
from trl_sim.task_api import ECHO_LIMIT, TaskState
from trl_sim.tasks import make_task

TASKS = ['grasp', 'conveyance', 'pick_and_place']


@pytest.fixture(scope='module', params=TASKS)
def task(request):
    return make_task(request.param)


def _started(task, seed=3, steps=6):
    """A state in mid-episode, with velocities, actuator targets and a step count that are not the defaults."""
    task.reset(seed=seed)
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        task.step(int(rng.integers(task.action_spec.num_actions)))
    return task.get_state()


def _snapshot(task):
    """Everything a refused set_state must leave alone, as bytes: the state, the raw MjData, the per-episode model
    fields the tasks write (basket colours, weld targets), the step counter and the image."""
    d, m = task.data, task.model
    raw = {k: getattr(d, k).tobytes() for k in ('qpos', 'qvel', 'act', 'ctrl', 'qacc', 'eq_active', 'xpos')}
    raw['time'] = d.time
    raw['model'] = (m.geom_rgba.tobytes(), m.eq_data.tobytes())
    raw['arm_targets'] = np.asarray(getattr(task, 'arm_targets', [])).tobytes()  # grasp: IK targets, not state
    return task.get_state(), raw, task.steps, task.observe().tobytes()


def _limited_joint(task):
    for i, name in enumerate(task.joints):
        j = task.model.joint(name).id
        if task.model.jnt_limited[j]:
            return i, name, task.model.jnt_range[j]
    raise AssertionError(f'{task.name}: no limited joint')


def _linear(task, i):
    return task.model.jnt_type[task.model.joint(task.joints[i]).id] == int(mujoco.mjtJoint.mjJNT_SLIDE)


def _drop(s, field_names, index, *fields):
    getattr(s, field_names).pop(index)
    for f in fields:
        if getattr(s, f):
            getattr(s, f).pop(index)


def _twice(s, names, *fields):
    getattr(s, names).append(getattr(s, names)[0])
    for f in fields:
        values = getattr(s, f)
        if values:
            values.append(copy.deepcopy(values[0]))


# Each bad kind changes a valid mid-episode state of the task and returns the regex its refusal must match.
def _nan_joint(task, s):
    s.joint_positions[1] = math.nan
    return r'joint_positions\[1\] = nan is not a finite number'


def _inf_velocity(task, s):
    s.joint_velocities[-1] = -math.inf
    return rf'joint_velocities\[{len(s.joint_names) - 1}\] = -inf is not a finite number'


def _inf_pose(task, s):
    s.object_poses[-1][0] = math.inf
    return rf"object_poses: pose of '{s.object_names[-1]}' holds NaN or inf"


def _nan_quaternion(task, s):
    s.object_poses[0][4] = math.nan
    return rf"object_poses: pose of '{s.object_names[0]}' holds NaN or inf"


def _nan_twist(task, s):
    s.object_twists[0][4] = math.nan
    return rf"object_twists: twist of '{s.object_names[0]}' must be 6 finite values"


def _nan_extra(task, s):
    s.extra_values[-1] = math.nan
    return rf'extra_values\[{len(s.extra_names) - 1}\] = nan is not a finite number'


def _string_value(task, s):
    s.object_poses[0][2] = '0.1'
    return rf"object_poses: pose of '{s.object_names[0]}' holds NaN or inf \(or a non-number\)"


def _joint_above_range(task, s):
    i, name, (lo, hi) = _limited_joint(task)
    s.joint_positions[i] = hi + 2 * task.range_tolerance
    return rf'joint {name} = {hi + 2 * task.range_tolerance:.4f} outside its range .*\(joint_positions'


def _joint_below_range(task, s):
    i, name, (lo, hi) = _limited_joint(task)
    s.joint_positions[i] = lo - 1.0
    return rf'joint {name} = {lo - 1.0:.4f} outside its range .*\(joint_positions'


def _joint_too_fast(task, s):
    limit = task.max_linear_speed if _linear(task, 0) else task.max_angular_speed
    s.joint_velocities[0] = -1.01 * limit
    return rf'joint {task.joints[0]} moves at .* \(joint_velocities\), faster than the limit {limit:g}'


def _hinge_too_fast(task, s):
    hinges = [i for i in range(len(task.joints)) if not _linear(task, i)]
    i = hinges[0] if hinges else len(task.joints) - 1  # conveyance: slides only
    limit = task.max_angular_speed if hinges else task.max_linear_speed
    s.joint_velocities[i] = 1.5 * limit
    return rf'joint {task.joints[i]} moves at .* \(joint_velocities\)'


def _object_too_fast(task, s):
    # each component below the limit, the speed (the norm) above it
    v = 0.8 * task.max_linear_speed
    s.object_twists[0][:3] = [v, -v, 0.0]
    return rf"object '{s.object_names[0]}' moves at {math.hypot(v, v):.4g} m/s \(object_twists\)"


def _object_spins_too_fast(task, s):
    w = 0.6 * task.max_angular_speed
    s.object_twists[-1][3:] = [w, w, w]
    return rf"object '{s.object_names[-1]}' moves at .* rad/s \(object_twists\)"


def _zero_quaternion(task, s):
    s.object_poses[0][3:] = [0.0, 0.0, 0.0, 0.0]
    return rf"orientation of '{s.object_names[0]}' is not a unit quaternion \(object_poses"


def _long_quaternion(task, s):
    s.object_poses[-1][3:] = [2.0, 0.0, 0.0, 0.0]
    return rf"orientation of '{s.object_names[-1]}' is not a unit quaternion \(object_poses: norm 2"


def _quaternion_past_tolerance(task, s):
    q = np.array(s.object_poses[0][3:])
    s.object_poses[0][3:] = list(q / np.linalg.norm(q) * 0.997)  # the documented tolerance is 1e-3
    return rf"orientation of '{s.object_names[0]}' is not a unit quaternion \(object_poses: norm 0.997"


def _steps_past_the_limit(task, s):
    s.extra_values[s.extra_names.index('steps')] = float(task.max_steps + 1)
    return rf'steps = {float(task.max_steps + 1)} must be an integer in \[0, {task.max_steps}\]'


def _duplicate_joint(task, s):
    _twice(s, 'joint_names', 'joint_positions', 'joint_velocities')
    return rf"joint_names: joint \['{task.joints[0]}'\] given more than once"


def _duplicate_object(task, s):
    _twice(s, 'object_names', 'object_poses', 'object_twists')
    return rf"object_names: object \['{s.object_names[0]}'\] given more than once"


def _duplicate_extra(task, s):
    _twice(s, 'extra_names', 'extra_values')
    return rf"extra_names: extra \['{s.extra_names[0]}'\] given more than once"


def _missing_joint(task, s):
    _drop(s, 'joint_names', -1, 'joint_positions', 'joint_velocities')
    return rf"joints \['{task.joints[-1]}'\] missing from joint_names"


def _missing_object(task, s):
    name = s.object_names[0]
    _drop(s, 'object_names', 0, 'object_poses', 'object_twists')
    return rf"objects \['{name}'\] missing from object_names"


def _missing_extra(task, s):
    _drop(s, 'extra_names', s.extra_names.index('steps'), 'extra_values')
    return r"extras \['steps'\] missing from extra_names"


def _missing_target(task, s):
    _drop(s, 'extra_names', 0, 'extra_values')
    return r"extras \['target_x'\] missing from extra_names"


def _unknown_joint(task, s):
    s.joint_names[0] = 'knee'
    return r"unknown joint \['knee'\] in joint_names"


def _unknown_object(task, s):
    s.object_names[0] = 'teapot'
    return r"unknown object \['teapot'\] in object_names"


def _unknown_extra(task, s):
    s.extra_names[-1] = 'fuel'
    return r"unknown extra \['fuel'\] in extra_names"


def _non_string_name(task, s):
    s.joint_names[0] = 7
    return r'joint_names holds non-strings \[7\]'


def _huge_name(task, s):
    s.object_names[0] = 'x' * 100_000
    return r"unknown object \['xxx.*\.\.\. in object_names"


def _under_the_floor(task, s):
    s.object_poses[0][2] = -0.2
    return rf"object '{s.object_names[0]}' reaches 0\.2\d+ m into the floor \(object_poses: "


def _just_past_the_floor_tolerance(task, s):
    # level, so the depth is the lowest point of the geom: its half height, size[0] for a sphere, size[2] for a box
    g = task.checks._geoms[s.object_names[-1]][0][0]
    half = {'grasp': 0.025, 'conveyance': 0.04, 'pick_and_place': 0.01}[task.name]
    assert state_checks._support(task.model, g, np.eye(3), np.array([0.0, 0.0, 1.0])) == pytest.approx(half)
    s.object_poses[-1][2:] = [half - task.floor_tolerance - 0.002, 1.0, 0.0, 0.0, 0.0]
    return rf"object '{s.object_names[-1]}' reaches {task.floor_tolerance + 0.002:.4f} m into the floor"


BAD = [_nan_joint, _inf_velocity, _inf_pose, _nan_quaternion, _nan_twist, _nan_extra, _string_value,
       _joint_above_range, _joint_below_range, _joint_too_fast, _hinge_too_fast, _object_too_fast,
       _object_spins_too_fast, _zero_quaternion, _long_quaternion, _quaternion_past_tolerance, _duplicate_joint,
       _duplicate_object, _duplicate_extra, _missing_joint, _missing_object, _missing_extra, _missing_target,
       _steps_past_the_limit, _unknown_joint, _unknown_object, _unknown_extra, _non_string_name, _huge_name,
       _under_the_floor, _just_past_the_floor_tolerance]


@pytest.mark.parametrize('bad', BAD, ids=[f.__name__.lstrip('_') for f in BAD])
def test_a_bad_state_is_refused_naming_the_field_and_changes_nothing(task, bad):
    state = _started(task)
    task.set_state(state)  # grasp's IK joint targets now follow from `state` alone, as in the twin below
    before = _snapshot(task)
    broken = copy.deepcopy(state)
    needle = bad(task, broken)
    with pytest.raises(ValueError, match=needle) as err:
        task.set_state(broken)
    assert len(str(err.value)) < ECHO_LIMIT + 400  # input quoted up to ECHO_LIMIT, the task's own names besides
    after = _snapshot(task)
    assert after[0] == before[0]                     # get_state
    assert after[1] == before[1]                     # raw MjData and the model fields the tasks write
    assert after[2:] == before[2:]                   # step counter, image
    # the next step goes on from the untouched state: as a twin restored from `state` steps
    stepped = task.step(0).observation
    twin = make_task(task.name)
    twin.set_state(state)
    assert np.array_equal(twin.step(0).observation, stepped)
    assert twin.get_state() == task.get_state()
    # and a valid set_state still round-trips exactly
    again = task.get_state()
    obs = task.observe()
    assert np.array_equal(task.set_state(again), obs) and task.get_state() == again


def test_the_limits_are_the_documented_ones():
    doc = state_checks.__doc__
    for name in ('RANGE_TOLERANCE', 'MAX_ANGULAR_SPEED', 'MAX_LINEAR_SPEED', 'QUAT_TOLERANCE', 'QUAT_EXACT',
                 'FLOOR_TOLERANCE', 'ECHO_LIMIT'):
        written = re.findall(rf'{name} = ([0-9.e-]+)', doc)
        value = ECHO_LIMIT if name == 'ECHO_LIMIT' else getattr(state_checks, name)
        assert written and all(float(w) == value for w in written), name
    from trl_sim.conveyance import Conveyance
    from trl_sim.grasp import Grasp
    from trl_sim.pick_and_place import PickAndPlace
    for cls in (Grasp, Conveyance):
        assert (cls.range_tolerance, cls.max_linear_speed, cls.max_angular_speed, cls.floor_tolerance) == (
            state_checks.RANGE_TOLERANCE, state_checks.MAX_LINEAR_SPEED, state_checks.MAX_ANGULAR_SPEED,
            state_checks.FLOOR_TOLERANCE)
    assert PickAndPlace.floor_tolerance == 0.08


def test_messages_quote_at_most_the_echo_limit_of_the_input(task):
    s = _started(task)
    s.joint_names[0] = 'q' * 10_000
    with pytest.raises(ValueError) as err:
        task.set_state(s)
    assert 'q' * (ECHO_LIMIT - 2) not in str(err.value) and 'q' * 20 in str(err.value)
    s = _started(task)
    s.extra_values[0] = '7' * 10_000
    with pytest.raises(ValueError, match=r'extra_values\[0\]') as err:
        task.set_state(s)
    assert len(str(err.value)) < ECHO_LIMIT + 100


def test_every_state_the_tasks_own_simulation_reaches_is_taken_back(task):
    """set_state must take whatever get_state gave: random walks from the task start and from every keyframe."""
    from trl_sim.keyframe_files import load_keyframes
    starts = [s for _, s in load_keyframes(task)] + [None, None]
    other = make_task(task.name)
    rng = np.random.default_rng(11)
    taken = 0
    for i, start in enumerate(starts):
        if start is None:
            task.reset(seed=i)
        else:
            task.set_state(start)
        for _ in range(25):
            if task.step(int(rng.integers(task.action_spec.num_actions))).terminated:
                break
            state = task.get_state()
            other.set_state(state)
            assert other.get_state() == state
            taken += 1
    assert taken > 100


def test_near_misses_within_the_tolerances_are_taken(task):
    s = _started(task)
    i, name, (lo, hi) = _limited_joint(task)
    s.joint_positions[i] = hi + 0.5 * task.range_tolerance  # MuJoCo's soft limits overshoot a little
    limit = task.max_linear_speed if _linear(task, 0) else task.max_angular_speed
    s.joint_velocities[0] = 0.99 * limit
    s.object_twists[0] = [0.7 * task.max_linear_speed, 0.7 * task.max_linear_speed, 0.0, 0.0, 0.0,
                          0.99 * task.max_angular_speed]
    task.set_state(s)
    assert task.get_state() == s


def test_a_nearly_unit_quaternion_is_normalised_and_an_exact_one_kept_bit_for_bit(task):
    s = _started(task)
    q = np.array([0.9997, -0.0159, 0.0166, 0.004])  # a 4-digit rounded keyframe quaternion: norm 1 - 2.8e-5
    s.object_poses[0][3:] = q.tolist()
    exact = list(s.object_poses[-1])
    task.set_state(s)
    got = task.get_state()
    assert got.object_poses[0][3:] == pytest.approx((q / np.linalg.norm(q)).tolist(), abs=1e-15)
    assert abs(np.linalg.norm(got.object_poses[0][3:]) - 1.0) < 1e-15
    if len(s.object_names) > 1:
        assert got.object_poses[-1] == exact  # already unit: untouched, to the last bit


def test_the_floor_check_uses_the_objects_shape_and_orientation(task):
    """A body placed level sits higher than the same body tilted: only the tilted one is refused (or, for the
    ball, the same either way)."""
    s = _started(task)
    name = s.object_names[0]
    g = task.checks._geoms[name][0][0]
    up = np.array([0.0, 0.0, 1.0])
    level = state_checks._support(task.model, g, np.eye(3), up)
    tilt = np.zeros(9)
    quat = np.array([math.cos(0.4), math.sin(0.4), 0.0, 0.0])  # 46 degrees about x
    mujoco.mju_quat2Mat(tilt, quat)
    tilted = state_checks._support(task.model, g, tilt.reshape(3, 3), up)
    z = level - task.floor_tolerance + 0.001  # level: 1 mm inside the tolerance
    s.object_poses[0][:3] = [s.object_poses[0][0], s.object_poses[0][1], z]
    s.object_poses[0][3:] = [1.0, 0.0, 0.0, 0.0]
    task.set_state(s)
    s.object_poses[0][3:] = quat.tolist()
    if tilted - level > 0.002:
        with pytest.raises(ValueError, match=f"object '{name}' reaches .* into the floor"):
            task.set_state(s)
    else:
        task.set_state(s)


SHAPES = [('sphere', '0.03'), ('capsule', '0.02 0.05'), ('cylinder', '0.05 0.01'), ('ellipsoid', '0.03 0.05 0.02'),
          ('box', '0.02 0.03 0.04'), ('mesh', None)]


def _one_geom_model(kind, size):
    verts = np.array([[0, 0, 0], [0.05, 0, 0], [0, 0.04, 0], [0, 0, 0.03], [0.02, 0.02, 0.02], [-0.01, 0.03, -0.02]])
    asset = (f'<asset><mesh name="m" vertex="{" ".join(map(str, verts.ravel()))}"/></asset>' if kind == 'mesh'
             else '')
    geom = 'type="mesh" mesh="m"' if kind == 'mesh' else f'type="{kind}" size="{size}"'
    return mujoco.MjModel.from_xml_string(f'<mujoco>{asset}<worldbody><geom name="floor" type="plane" size="1 1 1"/>'
                                          f'<body name="b"><freejoint/><geom name="g" {geom}/></body></worldbody>'
                                          f'</mujoco>')


@pytest.mark.parametrize('kind,size', [s for s in SHAPES if s[0] != 'cylinder'])  # cylinders: see PickAndPlace
def test_floor_depth_agrees_with_mujocos_own_plane_contacts(kind, size):
    model = _one_geom_model(kind, size)
    data, g = mujoco.MjData(model), model.geom('g').id
    rng = np.random.default_rng(1)
    for _ in range(30):
        quat = rng.normal(size=4)
        data.qpos[:] = [0.1, 0.2, 0.01, *(quat / np.linalg.norm(quat))]
        mujoco.mj_forward(model, data)
        depth = (state_checks._support(model, g, data.geom_xmat[g].reshape(3, 3), np.array([0.0, 0, 1]))
                 - data.geom_xpos[g][2])  # a mesh geom sits off its body's origin
        contact = -min((c.dist for c in data.contact[:data.ncon]), default=-0.0)
        assert depth == pytest.approx(contact, abs=1e-9) or (depth < 1e-9 and contact == 0.0)


@pytest.mark.parametrize('kind,size', SHAPES)
def test_lowest_point_of_every_geom_shape(kind, size):
    """_support against points sampled on the shape's surface (the mesh: its vertices), in random orientations."""
    model = _one_geom_model(kind, size)
    g = model.geom('g').id
    s = model.geom_size[g]
    rng = np.random.default_rng(0)
    u, v = rng.uniform(0, 2 * np.pi, 20000), rng.uniform(-1, 1, 20000)
    if kind == 'sphere':
        pts = s[0] * np.stack([np.sqrt(1 - v ** 2) * np.cos(u), np.sqrt(1 - v ** 2) * np.sin(u), v], 1)
    elif kind == 'capsule':
        sph = s[0] * np.stack([np.sqrt(1 - v ** 2) * np.cos(u), np.sqrt(1 - v ** 2) * np.sin(u), v], 1)
        pts = sph + np.outer(np.sign(rng.uniform(-1, 1, 20000)), [0, 0, s[1]])
    elif kind == 'cylinder':
        pts = np.stack([s[0] * np.cos(u), s[0] * np.sin(u), s[1] * np.sign(v)], 1)
    elif kind == 'ellipsoid':
        pts = s * np.stack([np.sqrt(1 - v ** 2) * np.cos(u), np.sqrt(1 - v ** 2) * np.sin(u), v], 1)
    elif kind == 'box':
        pts = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * s
    else:
        adr, n = model.mesh_vertadr[model.geom_dataid[g]], model.mesh_vertnum[model.geom_dataid[g]]
        pts = model.mesh_vert[adr:adr + n]  # the compiled mesh, in the geom's frame
    for _ in range(20):
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, quat)
        rot = rot.reshape(3, 3)
        normal = rng.normal(size=3)
        normal /= np.linalg.norm(normal)
        expected = -(pts @ rot.T @ normal).min()
        assert state_checks._support(model, g, rot, normal) == pytest.approx(expected, abs=2e-4)


def test_a_dropped_plate_sinks_deeper_than_the_default_floor_tolerance():
    """Why pick_and_place sets its own floor_tolerance: a plate dropped from the magnet goes further into the
    floor, for a moment, than FLOOR_TOLERANCE; set_state takes that state back."""
    from trl_sim.pick_and_place import PLATE_HALF, PickAndPlace
    task = PickAndPlace()
    task.reset(seed=5)
    x, y, yaw = task.target
    under = [x + 0.15 * math.cos(yaw), y + 0.15 * math.sin(yaw), PLATE_HALF, 1, 0, 0, 0]
    far = [[1.2 * math.cos(a), 1.2 * math.sin(a), PLATE_HALF, 1, 0, 0, 0] for a in (0, 2)]
    task.set_state(task.state_with({}, {'plate_0': under, 'plate_1': far[0], 'plate_2': far[1]}, {}))
    for a in (4, 2, 2, 2, 5):
        task.step(a)
    g = task.checks._geoms['plate_0'][0][0]
    deepest, other = 0.0, PickAndPlace()
    for _ in range(10):
        task.step(5)
        deepest = max(deepest, state_checks._support(task.model, g, task.data.geom_xmat[g].reshape(3, 3),
                                                     np.array([0, 0, 1.0])) - task.data.geom_xpos[g][2])
        state = task.get_state()
        other.set_state(state)
        assert other.get_state() == state
    assert state_checks.FLOOR_TOLERANCE < deepest < task.floor_tolerance


def test_state_checks_stand_alone():
    """StateChecks works on any model: a hinge, a slide and a box, with the documented defaults."""
    model = mujoco.MjModel.from_xml_string(
        '<mujoco><compiler angle="radian"/><worldbody><geom name="floor" type="plane" size="1 1 1"/>'
        '<body name="arm"><joint name="h" type="hinge" range="-1 1"/><geom size="0.1" contype="0" conaffinity="0"/>'
        '<body name="slider"><joint name="s" type="slide"/><geom size="0.1" contype="0" conaffinity="0"/></body></body>'
        '<body name="box" pos="0 0 0.1"><freejoint/><geom type="box" size="0.1 0.1 0.1"/></body></worldbody></mujoco>')
    checks = state_checks.StateChecks(model, ['h', 's'], ['box'])
    good = TaskState(['h', 's'], [0.5, 100.0], [], ['box'], [[0, 0, 0.1, 1, 0, 0, 0]])
    qpos, qvel = checks.check(good)
    assert qpos.tolist() == [0.5, 100.0, 0, 0, 0.1, 1, 0, 0, 0] and not qvel.any()  # s is not limited
    for change, needle in ((lambda s: s.joint_positions.__setitem__(0, 1.02), 'joint h = 1.0200 outside'),
                           (lambda s: s.object_poses[0].__setitem__(2, 0.1 - 0.045), "reaches 0.0450 m into")):
        bad = copy.deepcopy(good)
        change(bad)
        with pytest.raises(ValueError, match=needle):
            checks.check(bad)


@pytest.mark.parametrize('extras,values,needle', [
    (['row', 'col', 'row'], [0.0, 3.0, 1.0], r"extra_names: extra \['row'\] given more than once"),
    (['row', 'col'], [1e300, 3.0], r'cell \[1000000000.*\.\.\., 3\] is outside the 7 x 7 maze'),
    (['row', 'col', 'steps'], [0.0, 3.0, 1e300], r'steps = 1000000000.*\.\.\. outside'),
    (['row', 'col'], [math.nan, 3.0], r'extra_values\[0\] = nan is not a finite number'),
])
def test_the_maze_refuses_duplicates_and_quotes_huge_values_briefly(extras, values, needle):
    maze = make_task('maze7')
    maze.step(2)
    before = (maze.get_state(), maze.pos, maze.steps)
    with pytest.raises(ValueError, match=needle) as err:
        maze.set_state(TaskState(extra_names=extras, extra_values=values))
    assert len(str(err.value)) < ECHO_LIMIT and (maze.get_state(), maze.pos, maze.steps) == before
