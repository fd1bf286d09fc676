"""camera_model against MuJoCo's own renderer: a small sphere, drawn by MuJoCo, is centred on the pixel that K and
the optical frame predict (within 1 px), for non-square images and a camera turned and tilted like the tasks'.
And every MuJoCo task's camera_info is its camera's fovy and its image size."""
import mujoco
import numpy as np
import pytest

from trl_sim import camera_model

SCENE = """
<mujoco>
  <visual><quality shadowsize="0" offsamples="0"/></visual>
  <worldbody>
    <camera name="cam" pos="{pos}" xyaxes="{xyaxes}" fovy="{fovy}"/>
    <geom name="probe" type="sphere" size="0.01" pos="{probe}" rgba="1 0 0 1"/>
  </worldbody>
</mujoco>
"""


@pytest.mark.parametrize('pos,xyaxes,fovy,probe,size', [
    ('0 0 0', '1 0 0 0 1 0', 60, '0.1 0.05 -1', (80, 60)),           # looking down -z, off-axis probe
    ('0.05 0 0.12', '0 -1 0 0.2 0 1', 36, '0.5 0.15 0.1', (160, 32)),  # pick_and_place's camera and image shape
    ('0 0 1', '1 0 0 0 -1 0', 90, '-0.2 0.3 2.0', (64, 64)),           # turned over: looking up
])
def test_k_and_the_optical_frame_predict_where_mujoco_draws_a_point(pos, xyaxes, fovy, probe, size):
    model = mujoco.MjModel.from_xml_string(SCENE.format(pos=pos, xyaxes=xyaxes, fovy=fovy, probe=probe))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    width, height = size
    with mujoco.Renderer(model, height=height, width=width) as renderer:
        renderer.enable_segmentation_rendering()
        renderer.update_scene(data, camera='cam')
        seg = renderer.render()
    rows, cols = np.nonzero(seg[..., 0] == model.geom('probe').id)
    assert rows.size > 0, 'the probe is not in view'
    k = camera_model.intrinsics(fovy, width, height)
    u, v = camera_model.project(k, *camera_model.camera_pose(model, data, 'cam'), data.geom('probe').xpos)
    assert abs(u - cols.mean()) < 1.0 and abs(v - rows.mean()) < 1.0, ((u, v), (cols.mean(), rows.mean()))


def test_camera_info_fields_and_refusals():
    info = camera_model.camera_info_fields(90.0, 64, 48)
    assert info['distortion_model'] == 'plumb_bob' and info['d'] == [0.0] * 5
    assert info['k'] == pytest.approx([24.0, 0, 31.5, 0, 24.0, 23.5, 0, 0, 1])  # fy = 24 / tan(45 deg)
    assert info['p'] == pytest.approx([24.0, 0, 31.5, 0, 0, 24.0, 23.5, 0, 0, 0, 1, 0])
    assert info['r'] == [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0]
    with pytest.raises(ValueError, match='need 0 < fovy < 180'):
        camera_model.intrinsics(180.0, 64, 64)
    with pytest.raises(ValueError, match='behind the camera'):
        camera_model.project(np.eye(3), np.zeros(3), np.eye(3), [0.0, 0.0, 1.0])  # MuJoCo cameras look along -z


@pytest.mark.parametrize('name', ['grasp', 'conveyance', 'pick_and_place'])
def test_each_tasks_camera_info_is_its_camera(name):
    from trl_sim.tasks import make_task
    task = make_task(name)
    info = task.camera_info()
    fovy = float(task.model.cam_fovy[task.model.camera(task.camera).id])
    assert (info['width'], info['height']) == (task.width, task.height)
    assert info['k'] == pytest.approx(camera_model.camera_info_fields(fovy, task.width, task.height)['k'])
