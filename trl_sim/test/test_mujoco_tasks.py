"""What every MuJoCo task must do (paper App. C tasks in trl_sim): named models, fast render settings, stable
physics, exact reset-to-state, seeded determinism, refusal of bad actions."""
import numpy as np
import pytest

from trl_sim.mujoco_task import MODELS
from trl_sim.tasks import make_task

TASKS = ['grasp', 'conveyance', 'pick_and_place']


@pytest.fixture(scope='module', params=TASKS)
def task(request):
    return make_task(request.param)


def test_scene_names_everything_and_keeps_fast_render_settings(task):
    text = (MODELS / task.scene / 'scene.xml').read_text()
    assert 'shadowsize="0"' in text and 'offsamples="0"' in text
    m = task.model
    for kind, count in (('body', m.nbody), ('joint', m.njnt), ('geom', m.ngeom), ('actuator', m.nu),
                        ('camera', m.ncam)):
        unnamed = [i for i in range(count) if not getattr(m, kind)(i).name and not (kind == 'body' and i == 0)]
        assert not unnamed, f'{task.name}: unnamed {kind}s {unnamed}'


def test_one_second_of_random_actions_raises_no_warning(task):
    rng = np.random.default_rng(0)
    task.reset(seed=0)
    for _ in range(int(1.0 / (task.substeps * task.model.opt.timestep))):  # 1 s of simulated time
        step = task.step(int(rng.integers(task.action_spec.num_actions)))
        if step.terminated or step.truncated:
            task.reset()
    assert task.data.warning.number.sum() == 0


def test_observation_matches_its_spec(task):
    obs = task.reset(seed=1)
    expected = {'grasp': (64, 64), 'conveyance': (64, 64, 3), 'pick_and_place': (32, 160, 3)}[task.name]
    assert obs.shape == task.observation_spec.shape == expected
    assert obs.dtype == np.dtype(task.observation_spec.dtype) and np.isfinite(obs).all()


def test_get_then_set_state_reproduces_observation_and_future_bit_for_bit(task):
    rng = np.random.default_rng(3)
    task.reset(seed=3)
    for _ in range(25):
        task.step(int(rng.integers(task.action_spec.num_actions)))
    state, obs = task.get_state(), task.observe()
    actions = rng.integers(task.action_spec.num_actions, size=20)
    future = [task.step(int(a)).observation for a in actions]
    other = make_task(task.name)
    assert np.array_equal(other.set_state(state), obs)
    assert all(np.array_equal(other.step(int(a)).observation, f) for a, f in zip(actions, future))


def test_same_seed_same_trajectory(task):
    def run():
        t, rng = make_task(task.name), np.random.default_rng(9)
        t.reset(seed=9)
        return [t.step(int(a)).observation.tobytes() for a in rng.integers(t.action_spec.num_actions, size=30)]
    assert run() == run()


def test_bad_action_is_refused(task):
    n = task.action_spec.num_actions
    with pytest.raises(ValueError, match=rf'action {n} out of range \[0, {n}\)'):
        task.step(n)
