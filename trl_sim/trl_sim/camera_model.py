"""A MuJoCo camera as ROS describes cameras (no rclpy): sensor_msgs/CameraInfo's pinhole model and the optical
frame (REP 103 / REP 105 conventions).

MuJoCo renders a perspective camera with a vertical field of view `fovy`, square pixels and the principal point
at the image centre, without distortion. So in ROS's terms (pixel centres at integer coordinates, as OpenCV):
fy = (height / 2) / tan(fovy / 2), fx = fy, cx = (width - 1) / 2, cy = (height - 1) / 2; R = identity,
P = [K | 0] (a monocular camera), distortion_model plumb_bob with five zeros.

A MuJoCo camera looks along its -z axis with +y up; ROS's optical frame looks along +z with +y down and +x right.
The optical frame is therefore the camera frame turned 180 degrees about x (OPTICAL_IN_CAMERA).
"""
import math
from typing import Dict, Tuple

import numpy as np

# the optical frame's axes in the MuJoCo camera's frame: x kept, y and z flipped (a half turn about x)
OPTICAL_IN_CAMERA = np.diag([1.0, -1.0, -1.0])


def intrinsics(fovy_deg: float, width: int, height: int) -> np.ndarray:
    """K (3 x 3) of a MuJoCo camera rendering width x height images."""
    if not 0 < fovy_deg < 180 or width < 1 or height < 1:
        raise ValueError(f'camera: fovy {fovy_deg} degrees, {width} x {height} pixels: need 0 < fovy < 180, '
                         f'sizes >= 1')
    f = (height / 2.0) / math.tan(math.radians(fovy_deg) / 2.0)
    return np.array([[f, 0.0, (width - 1) / 2.0], [0.0, f, (height - 1) / 2.0], [0.0, 0.0, 1.0]])


def camera_info_fields(fovy_deg: float, width: int, height: int) -> Dict[str, object]:
    """sensor_msgs/CameraInfo's calibration fields (k, d, r, p, distortion_model, width, height)."""
    k = intrinsics(fovy_deg, width, height)
    p = np.hstack([k, np.zeros((3, 1))])
    return {'width': int(width), 'height': int(height), 'distortion_model': 'plumb_bob', 'd': [0.0] * 5,
            'k': [float(v) for v in k.ravel()], 'r': [float(v) for v in np.eye(3).ravel()],
            'p': [float(v) for v in p.ravel()]}


def camera_pose(model, data, camera: str) -> Tuple[np.ndarray, np.ndarray]:
    """The MuJoCo camera's position and rotation (columns: its axes) in the world, after mj_forward."""
    cam = model.camera(camera).id
    return data.cam_xpos[cam].copy(), data.cam_xmat[cam].reshape(3, 3).copy()


def project(k: np.ndarray, camera_position: np.ndarray, camera_rotation: np.ndarray, point) -> Tuple[float, float]:
    """The pixel (u, v; ROS convention) at which a world point appears, through the optical frame and K."""
    optical_rotation = camera_rotation @ OPTICAL_IN_CAMERA
    x, y, z = optical_rotation.T @ (np.asarray(point, dtype=float) - camera_position)
    if z <= 0:
        raise ValueError(f'point {list(point)} is behind the camera (optical z = {z:.3f} m)')
    u, v, w = k @ np.array([x / z, y / z, 1.0])
    return float(u / w), float(v / w)
