"""The learner's node configurations checked without ROS: each refusal names the parameter and what it needs (the
nodes turn these into a one-line exit 2; tests/ starts a few nodes to show that end to end)."""
import re

import pytest

from trl_common.task_types import TaskSpec
from trl_learning.curriculum_config import CurriculumNodeConfig
from trl_learning.policy_config import PolicyNodeConfig
from trl_learning.tendency_config import TendencyNodeConfig


@pytest.mark.parametrize('fields,needle', [
    ({}, 'parameter goal_file: required'),
    ({'goal_file': '/nonexistent.yaml'}, "goal_file = '/nonexistent.yaml': no such file"),
    ({'goal_file': 'GOAL', 'keyframes_file': '/none.yaml'}, "keyframes_file = '/none.yaml': no such file"),
    ({'goal_file': 'GOAL', 'num_actions': -1}, "num_actions = -1: must be >= 1 (or 0: the driver's task_spec's)"),
    ({'goal_file': 'GOAL', 'final_window': 0}, 'parameter final_window = 0: must be >= 1'),
    ({'goal_file': 'GOAL', 'service_retry_s': 40.0}, 'need 0 < service_retry_s <= service_timeout_s'),
    ({'goal_file': 'GOAL', 'candidate_ticket_timeout_s': 0.0},
     'parameter candidate_ticket_timeout_s = 0.0: must be > 0'),
    ({'goal_file': 'GOAL', 'max_keyframes': -1}, 'parameter max_keyframes = -1: must be >= 0'),
    ({'goal_file': 'GOAL', 'candidate_max_steps': -1},
     "parameter candidate_max_steps = -1: must be >= 0 (0: the task's own step limit) and <= 4294967295"),
    ({'goal_file': 'GOAL', 'candidate_max_steps': 1 << 32}, 'parameter candidate_max_steps = 4294967296: must be'),
    ({'goal_file': 'GOAL', 'walk_rule': 'levy'}, "parameter walk_rule = 'levy': one of uniform, self_avoiding"),
    ({'goal_file': 'GOAL', 'set_state_timeout_s': 0.5},
     'parameter set_state_timeout_s = 0.5: must be >= service_retry_s (1.0)'),
])
def test_curriculum_config_refusals(tmp_path, fields, needle):
    goal = tmp_path / 'goal.yaml'
    goal.write_text('- name: goal\n')
    fields = {k: (str(goal) if v == 'GOAL' else v) for k, v in fields.items()}
    with pytest.raises(ValueError, match=needle.replace('(', r'\(').replace(')', r'\)')):
        CurriculumNodeConfig(**fields).validate()
    CurriculumNodeConfig(goal_file=str(goal)).validate()  # the defaults pass


@pytest.mark.parametrize('fields,needle', [
    ({'mode': 'fly'}, "parameter mode = 'fly': 'train' or 'eval'"),
    ({'variant': 'ppo'}, "parameter variant = 'ppo'"),
    ({'num_actions': -2}, 'parameter num_actions = -2'),
    ({'eval_episodes': 0}, 'parameter eval_episodes = 0: must be >= 1'),
    ({'max_env_steps': -1}, 'parameter max_env_steps = -1'),
    ({'sim_node_format': '/sim'}, 'must contain {worker}'),
    ({'sim_node_format': '/sim/env{env}'}, 'must contain {worker}'),
    ({'sim_node_format': '/robot{robot}/driver'}, 'placeholders are {worker}, {env} and {lane} only'),
    ({'mode': 'eval'}, 'parameter run_dir: mode eval needs'),
    ({'eval_file': '../eval.json'}, "parameter eval_file = '../eval.json': a file name in run_dir ending .json"),
    ({'eval_file': 'eval.yaml'}, "parameter eval_file = 'eval.yaml'"),
    ({'eval_file': '.json'}, "parameter eval_file = '.json'"),
    ({'tendency_scale': -1.0}, 'parameter tendency_scale'),
    ({'baseline': 'icm'}, "parameter baseline = 'icm': '' or one of"),
    ({'demonstration_dir': 'demo'}, "parameter demonstration_dir = 'demo': only the baselines"),
    ({'baseline': 'pbrs_demo', 'demonstration_dir': 'demo'}, "no curriculum (curriculum empty, variant plain), got"),
    ({'baseline': 'pbrs_demo', 'curriculum': '', 'variant': 'plain'}, 'parameter demonstration_dir: baseline'),
    ({'baseline': 'data_efficient', 'curriculum': '', 'variant': 'plain', 'demonstration_dir': 'd',
      'demo_task_start_share': 1.5}, 'parameter demo_task_start_share = 1.5: must be in [0, 1]'),
    ({'baseline': 'pbrs_demo', 'curriculum': '', 'variant': 'plain', 'demonstration_dir': 'd', 'pbrs_sigma': 0.0},
     'parameter pbrs_sigma = 0.0: must be > 0'),
    ({'baseline': 'pbrs_demo', 'curriculum': '', 'variant': 'plain', 'demonstration_dir': 'd', 'pbrs_scale': -1.0},
     'parameter pbrs_scale = -1.0: must be >= 0'),
])
def test_policy_config_refusals(fields, needle):
    with pytest.raises(ValueError, match=re.escape(needle)):
        PolicyNodeConfig(**fields).validate()
    assert PolicyNodeConfig().validate().endpoints().tendency == '/trl/tendency_node'
    assert PolicyNodeConfig(variant='rcg').validate().endpoints().tendency == ''  # rcg gets no hints


@pytest.mark.parametrize('fields,needle', [
    ({'encoding': 'jpeg'}, "parameter encoding = 'jpeg'"),
    ({'encoding': 'mono8', 'obs_shape': [9]}, r'parameter obs_shape = \[9\]: mono8 images need \[height, width\]'),
    ({'encoding': 'rgb8', 'obs_shape': [9, 9, 4]}, r'rgb8 images need \[height, width, 3\]'),
    ({'task_spec': ''}, 'parameters obs_shape and encoding: required when task_spec is empty'),
    ({'task_spec': '', 'obs_shape': [9, 9], 'encoding': 'mono8', 'observation_encoding': 'rgb8'},
     "parameter observation_encoding = 'rgb8'"),
    ({'task_spec_timeout_s': 0.0}, 'parameter task_spec_timeout_s = 0.0'),
    ({'hint_mapping': 'linear'}, "parameter hint_mapping = 'linear'"),
    ({'epochs': 0}, 'epochs = 0'),
    ({'max_train_observations': 0}, 'max_train_observations = 0'),
])
def test_tendency_config_refusals(fields, needle):
    with pytest.raises(ValueError, match=needle):
        TendencyNodeConfig(**fields).validate()


def test_tendency_config_standalone_and_served_by_a_task_spec():
    alone = TendencyNodeConfig(task_spec='', obs_shape=[9, 9], encoding='mono8').validate()
    assert alone.observation_encoding == 'maze_codes'  # mono8 standalone: Maze codes, as before the task spec
    spec = TaskSpec('grasp', 7, (), (64, 64), '32FC1', 'depth', 300)
    served = TendencyNodeConfig().validate().serve(spec, '/w0/sim_node/task_spec')
    assert (served.obs_shape, served.encoding, served.observation_encoding) == ([64, 64], '32FC1', 'depth')
    with pytest.raises(ValueError, match=r'parameter obs_shape = \[9, 9\], but the task grasp'):
        TendencyNodeConfig(obs_shape=[9, 9]).validate().serve(spec, '/w0/sim_node/task_spec')


def test_the_a3c_check_takes_several_environments_per_worker():
    from trl_learning.a3c import A3CConfig
    from trl_learning.policy_config import check_a3c
    check_a3c(A3CConfig(observation_encoding=''))
    check_a3c(A3CConfig(envs_per_worker=4))  # the node suite steps E drivers per worker
    with pytest.raises(ValueError, match="parameter a3c.observation_encoding = 'jpeg'"):
        check_a3c(A3CConfig(observation_encoding='jpeg'))
    with pytest.raises(ValueError, match='envs_per_worker = 0'):
        A3CConfig(envs_per_worker=0).validate()


def test_each_lane_has_a_driver_of_its_own():
    """Lane w * E + k of worker w: environment k of worker w's sim node (the default format), or the driver a
    format with {env} or {lane} names (E robots); E = 1 is the worker's sim node itself, as before."""
    from trl_learning.endpoints import Endpoints
    assert [Endpoints().driver(w) for w in range(2)] == ['/trl/worker0/sim_node', '/trl/worker1/sim_node']
    three = PolicyNodeConfig().validate().endpoints(3)
    assert three.envs_per_worker == 3 and [three.worker_of(lane) for lane in (0, 2, 3, 5)] == [0, 0, 1, 1]
    assert [three.driver(lane) for lane in range(6)] == [f'/trl/worker{w}/sim_node/env{k}'
                                                         for w in range(2) for k in range(3)]
    robots = Endpoints(sim_node_format='/robot{lane}/driver', envs_per_worker=2)
    assert [robots.driver(lane) for lane in range(4)] == ['/robot0/driver', '/robot1/driver', '/robot2/driver',
                                                          '/robot3/driver']
    cells = Endpoints(sim_node_format='/cell{worker}/arm{env}/', envs_per_worker=2)
    assert cells.driver(3) == '/cell1/arm1/'
    assert len({Endpoints(envs_per_worker=4).driver(lane) for lane in range(12)}) == 12  # never shared
    # batched stepping is only for the lanes that are environments of one sim node (the default format, E > 1)
    assert [three.batch_node(w) for w in range(2)] == ['/trl/worker0/sim_node', '/trl/worker1/sim_node']
    assert Endpoints().batch_node(0) is None and robots.batch_node(0) is None and cells.batch_node(1) is None
    assert three.step_batch_lanes == ()  # none until check_drivers found the nodes' ~/step_batch


def test_the_tendency_node_takes_a_bgr8_or_16uc1_driver_and_receives_its_images_converted():
    """A driver that sends bgr8 (or depth in mm, 16UC1): the workers pass its images on as converted on arrival
    (rgb8, 32FC1), so that is what the tendency node's inputs must accept."""
    from trl_common.task_types import TaskSpec
    from trl_learning.tendency_config import TendencyNodeConfig
    cfg = TendencyNodeConfig(task_spec='', obs_shape=[48, 64, 3], encoding='bgr8').validate()
    assert cfg.observation_encoding == 'rgb8' and cfg.received_encoding == 'rgb8'
    served = TendencyNodeConfig().validate().serve(TaskSpec('robot', 3, (), (48, 64), '16UC1', 'depth', 50), 'x')
    assert served.encoding == '16UC1' and served.received_encoding == '32FC1'
    with pytest.raises(ValueError, match=r"parameter encoding = 'yuv422': one of \['16UC1'"):
        TendencyNodeConfig(task_spec='', obs_shape=[4, 4], encoding='yuv422').validate()
    with pytest.raises(ValueError, match=r'parameter obs_shape = \[48, 64\]: bgr8 images need \[height, width, 3\]'):
        TendencyNodeConfig(task_spec='', obs_shape=[48, 64], encoding='bgr8').validate()


def test_driver_failures_reach_the_workers_endpoints_and_zero_is_refused():
    from trl_learning.policy_config import PolicyNodeConfig
    assert PolicyNodeConfig().validate().endpoints().driver_failures == 3
    assert PolicyNodeConfig(driver_failures=1).validate().endpoints(2).driver_failures == 1
    with pytest.raises(ValueError, match='parameter driver_failures = 0: must be >= 1'):
        PolicyNodeConfig(driver_failures=0).validate()


def test_the_driver_deadlines_reach_the_workers_endpoints():
    endpoints = PolicyNodeConfig(set_state_timeout_s=120.0, step_timeout_s=5.0).validate().endpoints()
    t = endpoints.driver_timeouts
    assert (t.of('reset'), t.of('set_state'), t.of('step'), t.of('get_state')) == (60.0, 120.0, 5.0, 30.0)
    assert endpoints.timeout_s == 30.0  # the curriculum's and tendency node's calls keep service_timeout_s
    with pytest.raises(ValueError, match='parameter reset_timeout_s = 0.0: must be >= service_retry_s'):
        PolicyNodeConfig(reset_timeout_s=0.0).validate()


def test_the_progress_measure_reaches_the_workers_and_an_empty_span_is_refused():
    assert PolicyNodeConfig().validate().endpoints().progress == ()  # off by default
    on = PolicyNodeConfig(progress_extra='x', progress_from=2.5, progress_to=197.5625).validate().endpoints(2)
    assert on.progress == ('x', 2.5, 197.5625)
    with pytest.raises(ValueError, match=r"progress_from = 3.0 and progress_to = 3.0: must differ \(the span of "
                                         r"progress_extra 'x'\)"):
        PolicyNodeConfig(progress_extra='x', progress_from=3.0, progress_to=3.0).validate()
