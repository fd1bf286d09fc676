"""The TF frames of a MuJoCo task (no rclpy), from the model's bodies, for the sim node's /tf and /tf_static.

The tree (REP 105 names; the task says which bodies they are, `MujocoTask.base_body` and `end_effector`):

    world -> base_link -> end_effector
                       -> camera_link -> camera_optical_frame   (the last one static, camera_model's turn)

`base_link` is the robot's base body (the arm's base, the mobile agent; the world origin for a crane whose rails
are fixed). `camera_link` is the MuJoCo camera the observations come from, and `camera_optical_frame` the frame of
its images and camera_info. `end_effector` is a site or body of the gripper (the tool centre point where the task
has one). Every transform is the child's pose in its parent, after mj_forward.
"""
import dataclasses
from typing import List, Tuple

import mujoco
import numpy as np

from trl_sim.camera_model import OPTICAL_IN_CAMERA, camera_pose

WORLD, BASE, END_EFFECTOR, CAMERA, OPTICAL = 'world', 'base_link', 'end_effector', 'camera_link', \
    'camera_optical_frame'


@dataclasses.dataclass
class Frame:
    parent: str
    child: str
    translation: Tuple[float, float, float]
    rotation: Tuple[float, float, float, float]  # quaternion x, y, z, w (geometry_msgs order)


def quaternion_xyzw(rotation: np.ndarray) -> Tuple[float, float, float, float]:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(rotation, dtype=float).ravel())
    w, x, y, z = q
    return float(x), float(y), float(z), float(w)


def _relative(parent: Tuple[np.ndarray, np.ndarray], child: Tuple[np.ndarray, np.ndarray], parent_name: str,
              child_name: str) -> Frame:
    (pp, pr), (cp, cr) = parent, child
    return Frame(parent_name, child_name, tuple(float(v) for v in pr.T @ (cp - pp)), quaternion_xyzw(pr.T @ cr))


def _pose(model, data, name: str) -> Tuple[np.ndarray, np.ndarray]:
    """World pose of a site (preferred: a tool centre point) or a body; '' is the world origin."""
    if not name:
        return np.zeros(3), np.eye(3)
    if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name) >= 0:
        site = model.site(name).id
        return data.site_xpos[site].copy(), data.site_xmat[site].reshape(3, 3).copy()
    body = model.body(name).id
    return data.xpos[body].copy(), data.xmat[body].reshape(3, 3).copy()


def moving_frames(task) -> List[Frame]:
    """world -> base_link, base_link -> end_effector, base_link -> camera_link, for the task's current state."""
    model, data = task.model, task.data
    world = (np.zeros(3), np.eye(3))
    base = _pose(model, data, task.base_body)
    return [_relative(world, base, WORLD, BASE),
            _relative(base, _pose(model, data, task.end_effector), BASE, END_EFFECTOR),
            _relative(base, camera_pose(model, data, task.camera), BASE, CAMERA)]


def static_frames() -> List[Frame]:
    """camera_link -> camera_optical_frame: the same for every task (camera_model.OPTICAL_IN_CAMERA)."""
    return [Frame(CAMERA, OPTICAL, (0.0, 0.0, 0.0), quaternion_xyzw(OPTICAL_IN_CAMERA))]
