"""The data every trl-ros process shares (no rclpy, no trl_msgs): a task's resettable state, one step's result, the
action and observation specs, and the rule for quoting a caller's input in a refusal.

Like dm_env / Gymnasium, an episode ends either `terminated` (a terminal state of the MDP: do not bootstrap) or
`truncated` (the max-steps limit: bootstrap), never both. Rewards come as named terms ('task' = r_f).
A task's resettable state (paper Assumption 1) is a plain dict of named float values, so it maps one to one
onto trl_msgs/TaskState: joints (name -> position, velocity), object poses, and named extras; plus, for an
emulator, its opaque save state (snapshot).
The simulator (trl_sim), a robot driver and the learner (trl_learning) all use these types.
"""
import dataclasses
import math
from typing import Dict, List, Tuple

import numpy as np


@dataclasses.dataclass
class Step:
    observation: np.ndarray
    reward_terms: Dict[str, float]
    terminated: bool
    truncated: bool

    @property
    def reward(self) -> float:
        return float(sum(self.reward_terms.values()))


@dataclasses.dataclass
class ObservationSpec:
    shape: Tuple[int, ...]
    dtype: str            # numpy dtype name
    encoding: str         # sensor_msgs/Image encoding: 'mono8' (codes), 'rgb8', '32FC1' (depth in metres)


@dataclasses.dataclass
class ActionSpec:
    num_actions: int
    names: List[str]

    def check(self, action) -> int:
        if isinstance(action, (bool, np.bool_)) or not isinstance(action, (int, np.integer)):
            raise ValueError(f'action {action!r}: must be an integer index in [0, {self.num_actions})')
        if not 0 <= int(action) < self.num_actions:
            raise ValueError(f'action {int(action)} out of range [0, {self.num_actions}) '
                             f'({", ".join(f"{i}={n}" for i, n in enumerate(self.names))})')
        return int(action)


@dataclasses.dataclass
class TaskState:
    """Pure-Python mirror of trl_msgs/TaskState."""

    joint_names: List[str] = dataclasses.field(default_factory=list)
    joint_positions: List[float] = dataclasses.field(default_factory=list)
    joint_velocities: List[float] = dataclasses.field(default_factory=list)
    object_names: List[str] = dataclasses.field(default_factory=list)
    object_poses: List[List[float]] = dataclasses.field(default_factory=list)  # [x y z qw qx qy qz] each
    extra_names: List[str] = dataclasses.field(default_factory=list)
    extra_values: List[float] = dataclasses.field(default_factory=list)
    object_twists: List[List[float]] = dataclasses.field(default_factory=list)  # [vx vy vz wx wy wz] or empty
    # An emulator's or simulator's own save state, opaque to everyone but the driver that made it (Mario's NES
    # snapshot). Only that driver reads it; it refuses one that is not its own (a header and checksum). Not
    # part of vector(): the kernel and de-duplication see the named values only. Empty for every other task.
    snapshot: bytes = b''

    def vector(self) -> np.ndarray:
        """All values in a fixed order, for the curriculum's kernel and de-duplication."""
        parts = [self.joint_positions, self.joint_velocities, [v for p in self.object_poses for v in p],
                 [v for t in self.object_twists for v in t], self.extra_values]
        return np.array([v for part in parts for v in part], dtype=np.float64)

    def check_shape(self) -> None:
        """Lengths agree and every value is a finite number, or ValueError naming the field (quoting at most
        ECHO_LIMIT characters of the input)."""
        if len(self.joint_positions) != len(self.joint_names):
            raise ValueError(f'state: {len(self.joint_names)} joint names but {len(self.joint_positions)} positions')
        if self.joint_velocities and len(self.joint_velocities) != len(self.joint_names):
            raise ValueError(f'state: {len(self.joint_names)} joint names but {len(self.joint_velocities)} '
                             f'velocities')
        if len(self.object_poses) != len(self.object_names):
            raise ValueError(f'state: {len(self.object_names)} object names but {len(self.object_poses)} poses')
        for name, pose in zip(self.object_names, self.object_poses):
            if len(pose) != 7:
                raise ValueError(f'state: pose of {quote(name)} has {len(pose)} values, needs 7 (x y z qw qx qy qz)')
        if self.object_twists and len(self.object_twists) != len(self.object_names):
            raise ValueError(f'state: {len(self.object_names)} object names but {len(self.object_twists)} twists')
        for name, twist in zip(self.object_names, self.object_twists):
            if len(twist) != 6 or not all(_finite(v) for v in twist):
                raise ValueError(f'state: object_twists: twist of {quote(name)} must be 6 finite values '
                                 f'(vx vy vz wx wy wz)')
        if not isinstance(self.snapshot, (bytes, bytearray)):
            raise ValueError(f'state: snapshot must be bytes, not {type(self.snapshot).__name__}')
        if len(self.extra_values) != len(self.extra_names):
            raise ValueError(f'state: {len(self.extra_names)} extra names but {len(self.extra_values)} values')
        for field in ('joint_positions', 'joint_velocities', 'extra_values'):
            for i, v in enumerate(getattr(self, field)):
                if not _finite(v):
                    raise ValueError(f'state: {field}[{i}] = {quote(v)} is not a finite number')
        for name, pose in zip(self.object_names, self.object_poses):
            if not all(_finite(v) for v in pose):
                raise ValueError(f'state: object_poses: pose of {quote(name)} holds NaN or inf (or a non-number)')


def read_entries(path, what: str) -> list:
    """A non-empty YAML list from `path` (keyframe files), or ValueError naming the file."""
    import pathlib
    import yaml
    path = pathlib.Path(path)
    try:
        entries = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f'{path}: cannot read {what}: {exc}') from exc
    if not isinstance(entries, list) or not entries:
        raise ValueError(f'{path}: a {what} file is a non-empty list')
    return entries


# Refusals quote the caller's input (names, values) up to this many characters: a megabyte-long name sent to a
# service must not come back in its reply and the log.
ECHO_LIMIT = 200


def quote(value, limit: int = ECHO_LIMIT) -> str:
    """repr(value), cut to `limit` characters (ending in '...' when cut)."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + '...'


def _finite(v) -> bool:
    return isinstance(v, (int, float, np.floating, np.integer)) and math.isfinite(v)


# sensor_msgs/Image encodings a driver may send -> the image the learner gets from them
# (trl_common.ros.convert.image_from_msg converts): 'rgb8' (H, W, 3), 'mono8' (H, W), '32FC1' (H, W) metres.
LEARNER_IMAGES = {'rgb8': 'rgb8', 'bgr8': 'rgb8', 'rgba8': 'rgb8', 'bgra8': 'rgb8', 'mono8': 'mono8',
                  '8UC1': 'mono8', 'mono16': 'mono8', '32FC1': '32FC1', '16UC1': '32FC1'}


def learner_image(wire_encoding: str) -> str:
    """The learner's image kind for a driver's wire encoding (LEARNER_IMAGES); ValueError naming an encoding the
    learner cannot take, and the ones it can."""
    if wire_encoding not in LEARNER_IMAGES:
        raise ValueError(f'image encoding {quote(wire_encoding, 40)}: cannot convert it; one of '
                         f'{sorted(LEARNER_IMAGES)}')
    return LEARNER_IMAGES[wire_encoding]


@dataclasses.dataclass(frozen=True)
class TaskSpec:
    """What a driver's task is, declared once by the task (trl_sim's registry, or a robot driver) and published
    on the driver's latched `~/task_spec` topic (trl_msgs/TaskSpec): the learner's nodes read their action
    count, observation shape and encodings there instead of repeating them in their configs."""

    name: str
    num_actions: int
    action_names: Tuple[str, ...]
    observation_shape: Tuple[int, ...]   # [height, width] (mono8, 32FC1) or [height, width, 3] (rgb8)
    image_encoding: str                  # sensor_msgs/Image encoding on the wire: a LEARNER_IMAGES key
    observation_encoding: str            # how the learner encodes a frame: maze_codes | mono8 | rgb8 | depth
    max_steps: int                       # an episode is truncated after this many steps
    # state extras that count time in an episode (zeroed in start states, not in the kernel's vectors)
    episode_counters: Tuple[str, ...] = ()

    CHANNELS = {'mono8': 2, '32FC1': 2, 'rgb8': 3}        # by learner image kind (LEARNER_IMAGES' values)
    LEARNER = {'mono8': ('maze_codes', 'mono8'), '32FC1': ('depth',), 'rgb8': ('rgb8',)}

    @property
    def learner_image(self) -> str:
        """The image kind the learner gets from this driver's images: 'rgb8', 'mono8' or '32FC1'."""
        return learner_image(self.image_encoding)

    def check(self) -> 'TaskSpec':
        """The fields agree with one another, or ValueError naming the field."""
        if not self.name:
            raise ValueError('task spec: name is empty')
        if self.num_actions < 1 or len(self.action_names) not in (0, self.num_actions):
            raise ValueError(f'task spec {self.name}: num_actions = {self.num_actions} with '
                             f'{len(self.action_names)} action names')
        if self.image_encoding not in LEARNER_IMAGES:
            raise ValueError(f'task spec {self.name}: image_encoding {quote(self.image_encoding, 40)}: one of '
                             f'{sorted(LEARNER_IMAGES)}')
        kind = self.learner_image
        dims = self.CHANNELS[kind]
        if len(self.observation_shape) != dims or min(self.observation_shape, default=0) < 1 or (
                dims == 3 and self.observation_shape[2] != 3):
            raise ValueError(f'task spec {self.name}: observation_shape {list(self.observation_shape)} does not '
                             f'fit {self.image_encoding} images (the learner gets them as {kind}: '
                             f'{"[height, width, 3]" if dims == 3 else "[height, width]"})')
        if self.observation_encoding not in self.LEARNER[kind]:
            raise ValueError(f'task spec {self.name}: observation_encoding {quote(self.observation_encoding, 40)} '
                             f'for {self.image_encoding} images: one of {list(self.LEARNER[kind])}')
        if self.max_steps < 1:
            raise ValueError(f'task spec {self.name}: max_steps = {self.max_steps}: must be >= 1')
        if any(not n for n in self.episode_counters) or len(set(self.episode_counters)) != len(
                self.episode_counters):
            raise ValueError(f'task spec {self.name}: episode_counters {quote(list(self.episode_counters), 60)}: '
                             f'names must be non-empty and distinct')
        return self

    def served(self, given: Dict[str, object], source: str, names: Dict[str, str] = None) -> Dict[str, object]:
        """A node's settings of spec fields, checked against this spec: unset ones (0, '' or empty) take the
        spec's value; a set one that differs means this node cannot serve the driver's task (ValueError naming
        the parameter, both values and where the spec came from). `names`: spec field -> the node's parameter
        name, where they differ. Returns the resolved values, by spec field."""
        out, names = {}, names or {}
        for field, value in given.items():
            have = getattr(self, field)
            unset = value in (0, '', None) or (isinstance(value, (list, tuple)) and not value)
            if not unset and (list(value) if isinstance(value, (list, tuple)) else value) != (
                    list(have) if isinstance(have, tuple) else have):
                raise ValueError(f'parameter {names.get(field, field)} = {quote(value, 60)}, but the task {self.name} '
                                 f'of {source} has '
                                 f'{field} = {list(have) if isinstance(have, tuple) else have!r}: this node cannot '
                                 f'serve it (leave the parameter unset to take the task\'s)')
            out[field] = have
        return out
