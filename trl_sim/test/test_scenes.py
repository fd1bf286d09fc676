"""Every MuJoCo scene under trl_sim/models/ loads, keeps the fast render settings, and steps 1 s of random
controls without a MuJoCo warning (the Menagerie convention: a test that steps every scene)."""
import mujoco
import numpy as np
import pytest

from trl_sim.mujoco_task import MODELS

SCENES = sorted(MODELS.glob('*/scene.xml'))


def test_there_are_scenes():
    assert [p.parent.name for p in SCENES] == ['conveyance', 'grasp', 'pick_and_place']


@pytest.mark.parametrize('scene', SCENES, ids=lambda p: p.parent.name)
def test_scene_steps_one_second_of_random_controls(scene):
    text = scene.read_text()
    assert 'shadowsize="0"' in text and 'offsamples="0"' in text
    model = mujoco.MjModel.from_xml_path(str(scene))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    lo, hi = model.actuator_ctrlrange.T
    for _ in range(int(1.0 / model.opt.timestep)):
        data.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(model, data)
    assert data.warning.number.sum() == 0
    assert np.isfinite(data.qpos).all()
