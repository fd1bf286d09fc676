"""trl_common's pure core, without ROS: TaskSpec's checks and how a node's settings are served by it, the reply
cache's memory, and the state-file format's round trip on a hand-made state."""
import pytest

from trl_common.reply_cache import ReplyCache
from trl_common.state_files import entry_from_state, save_states, load_states
from trl_common.task_types import TaskSpec, TaskState

MAZE = dict(name='maze7', num_actions=4, action_names=('up', 'down', 'left', 'right'), observation_shape=(9, 9),
            image_encoding='mono8', observation_encoding='maze_codes', max_steps=100)


def _spec(**change):
    return TaskSpec(**dict(MAZE, **change))


def test_a_consistent_spec_passes_and_each_inconsistency_is_named():
    assert _spec().check() == _spec()
    assert _spec(image_encoding='rgb8', observation_shape=(64, 64, 3), observation_encoding='rgb8').check()
    assert _spec(image_encoding='32FC1', observation_shape=(64, 64), observation_encoding='depth').check()
    for change, needle in [({'name': ''}, 'name is empty'),
                           ({'num_actions': 0}, 'num_actions = 0'),
                           ({'action_names': ('a', 'b')}, 'with 2 action names'),
                           ({'image_encoding': 'yuv422'}, "image_encoding 'yuv422'"),
                           ({'image_encoding': 'bgr8'}, r'does not fit bgr8 images \(the learner gets them as rgb8'),
                           ({'observation_shape': (9, 9, 3)}, 'does not fit mono8'),
                           ({'image_encoding': 'rgb8', 'observation_shape': (9, 9, 4), 'observation_encoding': 'rgb8'},
                            'does not fit rgb8'),
                           ({'observation_shape': (0, 9)}, 'does not fit'),
                           ({'observation_encoding': 'depth'}, "observation_encoding 'depth' for mono8"),
                           ({'max_steps': 0}, 'max_steps = 0')]:
        with pytest.raises(ValueError, match=needle):
            _spec(**change).check()
    assert _spec(action_names=()).check()  # names are optional
    assert _spec(episode_counters=('steps',)).check()
    for counters in [('steps', 'steps'), ('',)]:
        with pytest.raises(ValueError, match='episode_counters .*: names must be non-empty and distinct'):
            _spec(episode_counters=counters).check()


def test_episode_counters_are_served_by_the_spec_and_a_differing_list_is_refused():
    spec = _spec(episode_counters=('elapsed',))
    assert spec.served({'episode_counters': []}, 'here') == {'episode_counters': ('elapsed',)}
    assert spec.served({'episode_counters': ['elapsed']}, 'here') == {'episode_counters': ('elapsed',)}
    with pytest.raises(ValueError, match=r"parameter episode_counters = \['steps'\], but the task maze7 of "
                                         r"/d/task_spec has episode_counters = \['elapsed'\]"):
        spec.served({'episode_counters': ['steps']}, '/d/task_spec')


def test_unset_settings_take_the_spec_and_a_differing_one_is_refused_naming_the_field():
    spec = _spec()
    assert spec.served({'num_actions': 0, 'observation_shape': [], 'image_encoding': '', 'max_steps': 0}, 'here') == \
        {'num_actions': 4, 'observation_shape': (9, 9), 'image_encoding': 'mono8', 'max_steps': 100}
    assert spec.served({'num_actions': 4, 'observation_shape': [9, 9]}, 'here') == \
        {'num_actions': 4, 'observation_shape': (9, 9)}  # set by hand and equal: fine
    with pytest.raises(ValueError, match=r"parameter num_actions = 5, but the task maze7 of /w0/sim_node/task_spec "
                                         r"has num_actions = 4"):
        spec.served({'num_actions': 5}, '/w0/sim_node/task_spec')
    with pytest.raises(ValueError, match=r'parameter observation_shape = \[64, 64\], .* observation_shape = \[9, 9\]'):
        spec.served({'observation_shape': [64, 64]}, 'here')
    with pytest.raises(ValueError, match="parameter image_encoding = 'rgb8'"):
        spec.served({'image_encoding': 'rgb8'}, 'here')


def test_the_reply_cache_answers_repeats_forgets_the_oldest_and_never_caches_id_0():
    cache = ReplyCache(size=2)
    cache.put(1, 'a')
    cache.put(2, 'b')
    assert cache.get(1) == 'a' and cache.hits == 1  # 1 is now the most recent
    cache.put(3, 'c')                                # so 2 is the one forgotten
    assert cache.get(2) is None and cache.get(1) == 'a' and cache.get(3) == 'c'
    cache.put(0, 'never')
    assert cache.get(0) is None
    with pytest.raises(ValueError, match='size = 0'):
        ReplyCache(size=0)


def test_a_state_file_round_trips_a_hand_made_state(tmp_path):
    state = TaskState(joint_names=['j1'], joint_positions=[0.5], joint_velocities=[0.0], object_names=['cube'],
                      object_poses=[[0.1, 0.2, 0.3, 1.0, 0.0, 0.0, 0.0]], extra_names=['steps'], extra_values=[0.0])
    path = save_states(tmp_path / 'goal.yaml', [('goal', state)], comment='a test')
    (name, back), = load_states(path, state)
    assert name == 'goal' and back.vector().tolist() == state.vector().tolist()
    assert entry_from_state('goal', state)['joints'] == {'j1': 0.5}


def test_a_snapshot_is_carried_but_never_part_of_the_state_vector():
    from trl_common.task_types import TaskState
    a = TaskState(extra_names=['x', 'steps'], extra_values=[2.5, 0.0], snapshot=b'\x00emulator')
    b = TaskState(extra_names=['x', 'steps'], extra_values=[2.5, 0.0], snapshot=b'\x01emulator')
    assert a.vector().tolist() == b.vector().tolist() == [2.5, 0.0] and a != b
    assert TaskState().snapshot == b''
    a.check_shape()
    with pytest.raises(ValueError, match='state: snapshot must be bytes, not list'):
        TaskState(snapshot=[1, 2]).check_shape()
