"""Translation between the pure task API and trl_msgs (message types only; no node, no rclpy executor)."""
import array

import numpy as np
from geometry_msgs.msg import Pose, Twist
from sensor_msgs.msg import Image
from trl_msgs.msg import Observation, RewardTerms
from trl_msgs.msg import TaskState as TaskStateMsg

from trl_common.task_types import TaskState, learner_image


def state_from_msg(msg: TaskStateMsg) -> TaskState:
    poses = [[p.position.x, p.position.y, p.position.z, p.orientation.w, p.orientation.x, p.orientation.y,
              p.orientation.z] for p in msg.object_poses]
    twists = [[t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z]
              for t in msg.object_twists]
    return TaskState(list(msg.joints.name), list(msg.joints.position), list(msg.joints.velocity),
                     list(msg.object_names), poses, list(msg.extra_names), list(msg.extra_values), twists,
                     bytes(msg.snapshot))


def state_to_msg(state: TaskState, stamp=None, frame_id: str = 'world') -> TaskStateMsg:
    msg = TaskStateMsg()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.joints.name = list(state.joint_names)
    msg.joints.position = [float(v) for v in state.joint_positions]
    msg.joints.velocity = [float(v) for v in state.joint_velocities]
    msg.object_names = list(state.object_names)
    for values in state.object_poses:
        pose = Pose()
        (pose.position.x, pose.position.y, pose.position.z, pose.orientation.w, pose.orientation.x,
         pose.orientation.y, pose.orientation.z) = [float(v) for v in values]
        msg.object_poses.append(pose)
    for values in state.object_twists:
        twist = Twist()
        (twist.linear.x, twist.linear.y, twist.linear.z, twist.angular.x, twist.angular.y,
         twist.angular.z) = [float(v) for v in values]
        msg.object_twists.append(twist)
    msg.extra_names = list(state.extra_names)
    msg.extra_values = [float(v) for v in state.extra_values]
    msg.snapshot = array.array('B', bytes(state.snapshot))  # an array takes rclpy's fast path, no per-byte check
    return msg


def image_msg(obs: np.ndarray, encoding: str, stamp=None, frame_id: str = 'camera') -> Image:
    img = Image()
    if stamp is not None:
        img.header.stamp = stamp
    img.header.frame_id = frame_id
    arr = np.ascontiguousarray(obs)
    img.height, img.width = int(arr.shape[0]), int(arr.shape[1])
    img.encoding = encoding
    img.is_bigendian = 0
    img.step = int(arr.strides[0])
    img.data = arr.tobytes()
    return img


# sensor_msgs/Image encodings (sensor_msgs/image_encodings.hpp names) -> (dtype, channels) on the wire; what the
# learner gets from each: trl_common.task_types.LEARNER_IMAGES.
IMAGE_ENCODINGS = {
    'rgb8': (np.uint8, 3), 'bgr8': (np.uint8, 3), 'rgba8': (np.uint8, 4), 'bgra8': (np.uint8, 4),
    'mono8': (np.uint8, 1), '8UC1': (np.uint8, 1), 'mono16': (np.uint16, 1), '32FC1': (np.float32, 1),
    '16UC1': (np.uint16, 1),
}


def image_from_msg(img: Image) -> np.ndarray:
    """The image as the learner takes it (trl_common.task_types.learner_image): rgb8 (bgr8, rgba8, bgra8
    reordered, alpha dropped), mono8 (8UC1 as is; mono16 scaled to 8 bits, >> 8), 32FC1 depth in metres
    (16UC1: depth in mm, as REP 118 has it; 0 = no reading stays 0, since a NaN would poison the network).
    Rows may be padded (step > width x pixel size, as camera drivers send them); multi-byte pixels are read in
    the message's byte order (is_bigendian) and returned in the machine's. ValueError naming what is wrong."""
    learner_image(img.encoding)  # one it cannot convert: ValueError naming it
    dtype, channels = IMAGE_ENCODINGS[img.encoding]
    item = np.dtype(dtype).itemsize
    row = img.width * channels * item
    if img.height and img.step < row:
        raise ValueError(f'image of {img.width} x {img.height} {img.encoding}: step {img.step} is shorter than a '
                         f'row of {row} bytes')
    expected = img.height * img.step
    if len(img.data) != expected:
        raise ValueError(f'image of {img.width} x {img.height} {img.encoding} with step {img.step} needs '
                         f'{expected} bytes, has {len(img.data)}')
    if img.height and img.step % item:
        raise ValueError(f'image {img.encoding}: step {img.step} is not a whole number of {item}-byte values')
    wire = np.dtype(dtype).newbyteorder('>' if img.is_bigendian else '<') if item > 1 else np.dtype(dtype)
    rows = np.frombuffer(bytes(img.data), dtype=np.uint8).reshape(img.height, img.step)[:, :row]
    arr = np.ascontiguousarray(rows).view(wire).astype(dtype, copy=False)  # native byte order
    arr = arr.reshape((img.height, img.width) if channels == 1 else (img.height, img.width, channels))
    enc = img.encoding
    if enc in ('bgr8', 'bgra8'):
        return np.ascontiguousarray(arr[..., 2::-1])
    if enc == 'rgba8':
        return np.ascontiguousarray(arr[..., :3])
    if enc == 'mono16':
        return (arr >> 8).astype(np.uint8)
    if enc == '16UC1':
        return arr.astype(np.float32) / 1000.0
    return arr


def observation_msg(obs: np.ndarray, encoding: str, stamp=None, frame_id: str = 'camera') -> Observation:
    msg = Observation()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.image = image_msg(obs, encoding, stamp, frame_id)
    return msg


def reward_msg(terms: dict) -> RewardTerms:
    return RewardTerms(total=float(sum(terms.values())), names=list(terms), values=[float(v) for v in terms.values()])


def msg_from_fields(msg_type, source, stamp=None):
    """A message whose fields (all but the header) are `source`'s attributes of the same names: a core status
    or statistics object (trl_learning's CurriculumStatus -> PhaseStatus, StatsSnapshot -> TrainingStats). A
    field the source lacks is an AttributeError naming it, so message and core cannot drift apart silently."""
    msg = msg_type()
    for name in msg_type.get_fields_and_field_types():
        if name != 'header':
            setattr(msg, name, getattr(source, name))
    if stamp is not None:
        msg.header.stamp = stamp
    return msg
