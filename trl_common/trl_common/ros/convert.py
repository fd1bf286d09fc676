"""Translation between the pure task API and trl_msgs (message types only; no node, no rclpy executor)."""
import numpy as np
from geometry_msgs.msg import Pose, Twist
from sensor_msgs.msg import Image
from trl_msgs.msg import Observation, RewardTerms
from trl_msgs.msg import TaskState as TaskStateMsg

from trl_common.task_types import TaskState


def state_from_msg(msg: TaskStateMsg) -> TaskState:
    poses = [[p.position.x, p.position.y, p.position.z, p.orientation.w, p.orientation.x, p.orientation.y,
              p.orientation.z] for p in msg.object_poses]
    twists = [[t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z]
              for t in msg.object_twists]
    return TaskState(list(msg.joints.name), list(msg.joints.position), list(msg.joints.velocity),
                     list(msg.object_names), poses, list(msg.extra_names), list(msg.extra_values), twists)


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


def image_from_msg(img: Image) -> np.ndarray:
    dtypes = {'mono8': (np.uint8, 1), 'rgb8': (np.uint8, 3), '32FC1': (np.float32, 1)}
    if img.encoding not in dtypes:
        raise ValueError(f'image encoding {img.encoding!r}: one of {sorted(dtypes)}')
    dtype, channels = dtypes[img.encoding]
    row = img.width * channels * np.dtype(dtype).itemsize
    expected = img.height * row
    if len(img.data) != expected:
        raise ValueError(f'image of {img.width} x {img.height} {img.encoding} needs {expected} bytes, has '
                         f'{len(img.data)}')
    # rows are packed (the data length says so): a step that disagrees is a malformed message, not a padding
    if img.height and img.step != row:
        raise ValueError(f'image of {img.width} x {img.height} {img.encoding}: step {img.step}, its rows have '
                         f'{row} bytes')
    if img.is_bigendian and np.dtype(dtype).itemsize > 1:
        dtype = np.dtype(dtype).newbyteorder('>')  # read as sent (sensor_msgs/Image), returned in native order
    arr = np.frombuffer(bytes(img.data), dtype=dtype).astype(dtypes[img.encoding][0], copy=False)
    shape = (img.height, img.width) if channels == 1 else (img.height, img.width, channels)
    return arr.reshape(shape)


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
