"""Goal and key states as YAML (trl_common.state_files) and the tasks' goal states (trl_sim.goals)."""
import pytest

from trl_sim.goals import goal_state
from trl_common.state_files import entry_from_state, load_states, save_states, state_from_entry
from trl_sim.tasks import make_task


@pytest.mark.parametrize('name', ['maze7', 'grasp', 'conveyance', 'pick_and_place', 'mario'])
def test_goal_states_are_reached_and_round_trip_through_yaml(name, tmp_path):
    task = make_task(name)
    goal = goal_state(task)
    task.set_state(goal)
    assert task.get_state().vector().tolist() == pytest.approx(goal.vector().tolist(), abs=1e-9)
    path = save_states(tmp_path / 'goal.yaml', [('goal', goal)], comment=f'goal of {name}')
    template = make_task(name).get_state()
    [(label, loaded)] = load_states(path, template)
    assert label == 'goal' and loaded.vector().tolist() == pytest.approx(goal.vector().tolist(), abs=1e-12)
    assert loaded.snapshot == goal.snapshot  # empty but for an emulator's (mario): the bytes, base64 in the file
    assert path.read_text().startswith(f'# goal of {name}')


def test_missing_values_come_from_the_template():
    task = make_task('grasp')
    template = task.get_state()
    state = state_from_entry({'name': 'k', 'joints': {'elbow_joint': 1.0}}, template)
    assert dict(zip(state.joint_names, state.joint_positions))['elbow_joint'] == 1.0
    assert state.joint_positions[0] == template.joint_positions[0]
    assert not any(state.joint_velocities)


@pytest.mark.parametrize('entry,needle', [
    ({'name': 'k', 'joints': {'knee': 1.0}}, r"unknown joint \['knee'\]"),
    ({'name': 'k', 'objects': {'cube': [0, 0]}}, 'pose of .cube. has 2 values'),
    ({'name': 'k', 'joints': {'elbow_joint': float('nan')}}, 'not a finite number'),
    ({'name': 'k', 'joints': {'elbow_joint': 'high'}}, 'could not convert'),
    ({'name': 'k', 'pose': {}}, 'an entry is a mapping'),
    ({'name': 'k', 'joints': [1, 2]}, 'joints must be a mapping'),
])
def test_bad_entries_name_the_problem(entry, needle):
    with pytest.raises(ValueError, match=needle):
        state_from_entry(entry, make_task('grasp').get_state(), 'goal.yaml')


def test_entry_from_state_keeps_only_what_is_set():
    maze = make_task('maze7')
    entry = entry_from_state('exit', goal_state(maze))
    assert entry == {'name': 'exit', 'extras': {'row': 6.0, 'col': 3.0, 'steps': 0.0}}


def test_a_snapshot_round_trips_as_base64_and_bad_text_is_named():
    mario = make_task('mario')
    mario.step(3)
    state = mario.get_state()
    entry = entry_from_state('jump', state)
    mario.reset()  # a template with another snapshot: the entry's own must be the one taken
    assert isinstance(entry['snapshot'], str) and state_from_entry(entry, mario.get_state()) == state
    without = state_from_entry({'name': 'k'}, state)  # no snapshot in the entry: the template's
    assert without.snapshot == state.snapshot
    with pytest.raises(ValueError, match='goal.yaml: snapshot is not base64 text'):
        state_from_entry({'name': 'k', 'snapshot': 'not base64!'}, state, 'goal.yaml')
