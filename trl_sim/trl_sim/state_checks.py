"""What every MuJoCo task's set_state refuses before it touches MjData: a state the physics cannot take raises
ValueError naming the offending field (quoting at most task_api.ECHO_LIMIT = 200 characters of the input), and the
simulation stays exactly as it was (qpos, qvel, act, ctrl, time, extras, the episode's step counter).

Refused:
- wrong lengths; NaN, inf or a non-number anywhere (TaskState.check_shape);
- a name that is not a string, is given twice or is unknown; a joint, object or extra of the task left out
  (joint velocities and object twists may be left out as a whole, meaning zero, as trl_msgs/TaskState allows);
- a limited joint more than `range_tolerance` (RANGE_TOLERANCE = 0.01 rad or m) outside its range;
- a hinge joint or an object turning faster than `max_angular_speed` (MAX_ANGULAR_SPEED = 200 rad/s), a slide
  joint or an object moving faster than `max_linear_speed` (MAX_LINEAR_SPEED = 10 m/s); an object's speeds are
  the norms of the linear and the angular part of its twist;
- an object quaternion whose norm is off 1 by more than QUAT_TOLERANCE = 1e-3: no orientation but a mistake (a
  zero quaternion, Euler angles or a position in its place). Within it the quaternion is normalised, except when
  it is within QUAT_EXACT = 1e-12 of unit norm (what MuJoCo's own normalisation leaves), kept bit for bit so that
  get_state -> set_state stays exact. Not 1e-6: the shipped keyframes, rounded to 4 digits, are off by up to 5e-5;
- an object whose collision geoms reach further below a floor (a plane of the world body that they collide with)
  than `floor_tolerance` (FLOOR_TOLERANCE = 0.04 m; pick_and_place allows more, see there). The depth is the
  lowest point of each geom's shape once the object is placed (mj_kinematics in a scratch MjData), not a contact
  depth: MuJoCo 4.0.1's plane-cylinder collision reports false depths for flat cylinders (the plates).

The limits are class attributes of MujocoTask (range_tolerance, max_linear_speed, max_angular_speed,
floor_tolerance), so a task can set its own; every limit leaves room for every state the task's own simulation
reaches, because set_state must take back whatever get_state returned (the curriculum's random walks do).
"""
import math
from typing import Sequence, Tuple

import mujoco
import numpy as np

from trl_sim.task_api import TaskState, require_names

# MuJoCo's enums as plain ints: a numpy integer from the model is never `in` a tuple of pybind11 enums
SPHERE, CAPSULE, CYLINDER, ELLIPSOID, BOX, MESH, PLANE = (int(getattr(mujoco.mjtGeom, f'mjGEOM_{k}')) for k in (
    'SPHERE', 'CAPSULE', 'CYLINDER', 'ELLIPSOID', 'BOX', 'MESH', 'PLANE'))
HINGE, SLIDE = int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)

# MuJoCo's joint limits are soft: the simulation itself ends up a little past them. Positions further than this
# outside a limited joint's range are refused.
RANGE_TOLERANCE = 0.01
# At 10 m/s a body moves 2-5 cm per physics step (2-5 ms here), as far as the tasks' smallest collision geoms are
# thick (plates 2 cm, fingers 1.2-2.4 cm, cube 5 cm): faster bodies pass through each other between two collision
# checks. The tasks themselves stay below 2.5 m/s (measured: random walks from every keyframe, scripted runs).
MAX_LINEAR_SPEED = 10.0   # m/s: slide joints, object linear velocity
# 200 rad/s turns a body 1 rad per 5 ms physics step: one step's contact points no longer describe the next. The
# tasks reach ~35 rad/s (a rolling ball or a tumbling plate) and 2.2 rad/s at the hinge joints.
MAX_ANGULAR_SPEED = 200.0  # rad/s: hinge joints, object angular velocity
QUAT_TOLERANCE = 1e-3
QUAT_EXACT = 1e-12
# MuJoCo's contacts are soft: a cube or ball pressed by the gripper or the crane's fingers sinks up to 2.4 cm into
# the floor in the simulation itself (measured, grasp and conveyance), and set_state must take such states back.
# Deeper is a placement mistake (a wrong frame or unit, an object under the floor).
FLOOR_TOLERANCE = 0.04  # m


def require_all(given: Sequence[str], known: Sequence[str], what: str) -> None:
    given = set(given)
    missing = [n for n in known if n not in given]
    if missing:
        raise ValueError(f'state: {what}s {missing} missing from {what}_names; set_state needs every {what} of '
                         f'{list(known)}')


def _support(model: mujoco.MjModel, g: int, rot: np.ndarray, normal: np.ndarray) -> float:
    """How far geom `g` (rotation `rot`, world frame) reaches from its centre along -normal."""
    size, kind = model.geom_size[g], int(model.geom_type[g])
    local = rot.T @ normal  # the floor normal in the geom's frame
    if kind == SPHERE:
        return float(size[0])
    if kind == CAPSULE:
        return float(abs(local[2]) * size[1] + size[0])
    if kind == CYLINDER:
        return float(abs(local[2]) * size[1] + size[0] * np.sqrt(max(0.0, 1.0 - local[2] ** 2)))
    if kind == ELLIPSOID:
        return float(np.linalg.norm(local * size))
    if kind == BOX:
        return float(np.abs(local) @ size)
    if kind == MESH:
        mesh = model.geom_dataid[g]
        verts = model.mesh_vert[model.mesh_vertadr[mesh]:model.mesh_vertadr[mesh] + model.mesh_vertnum[mesh]]
        return float(-(verts @ local).min())
    return float(model.geom_rbound[g])  # anything else: its bounding sphere (errs towards refusing)


class StateChecks:
    """A model's joints, free bodies and floors, looked up once; `check` judges a TaskState against them."""

    def __init__(self, model: mujoco.MjModel, joints: Sequence[str], free_bodies: Sequence[str],
                 range_tolerance: float = RANGE_TOLERANCE, max_linear_speed: float = MAX_LINEAR_SPEED,
                 max_angular_speed: float = MAX_ANGULAR_SPEED, floor_tolerance: float = FLOOR_TOLERANCE):
        self.model, self.joints, self.free_bodies = model, tuple(joints), tuple(free_bodies)
        self.range_tolerance, self.floor_tolerance = float(range_tolerance), float(floor_tolerance)
        self.max_linear_speed, self.max_angular_speed = float(max_linear_speed), float(max_angular_speed)
        self._joints = []  # (name, qpos address, dof address, limited, lo, hi, linear?)
        for name in self.joints:
            j = model.joint(name).id
            kind = int(model.jnt_type[j])
            if kind not in (HINGE, SLIDE):
                raise ValueError(f'joint {name}: a task joint is a hinge or a slide (free bodies are objects)')
            lo, hi = model.jnt_range[j]
            self._joints.append((name, model.jnt_qposadr[j], model.jnt_dofadr[j], bool(model.jnt_limited[j]),
                                 float(lo), float(hi), kind == SLIDE))
        self._objects = [(b, model.jnt_qposadr[model.body(b).jntadr[0]], model.jnt_dofadr[model.body(b).jntadr[0]])
                         for b in self.free_bodies]
        # floors: planes of the world body, as (geom, name, normal, a point on the plane) in the world frame
        self._floors = []
        for g in range(model.ngeom):
            if int(model.geom_type[g]) == PLANE and model.geom_bodyid[g] == 0:
                rot = np.zeros(9)
                mujoco.mju_quat2Mat(rot, model.geom_quat[g])
                self._floors.append((g, model.geom(g).name or f'plane {g}', rot.reshape(3, 3)[:, 2].copy(),
                                     model.geom_pos[g].copy()))
        # each object's collision geoms that can touch a floor (its own body and the bodies below it)
        self._geoms = {}
        for b in self.free_bodies:
            root = model.body(b).id
            below = {root}
            for body in range(root + 1, model.nbody):  # MuJoCo numbers a subtree after its root
                if model.body_parentid[body] in below:
                    below.add(body)
            self._geoms[b] = [(g, f) for g in range(model.ngeom) if model.geom_bodyid[g] in below
                              for f in range(len(self._floors)) if self._collide(g, self._floors[f][0])]
        self._scratch = mujoco.MjData(model)  # the floor check places objects here, never in the task's MjData

    def _collide(self, a: int, b: int) -> bool:
        m = self.model
        return bool(m.geom_contype[a] & m.geom_conaffinity[b] or m.geom_contype[b] & m.geom_conaffinity[a])

    def check(self, state: TaskState) -> Tuple[np.ndarray, np.ndarray]:
        """The qpos and qvel that `state` puts into MjData (the rest as mj_resetData leaves it: qpos0, zero
        velocities), or ValueError naming the field. Task extras are the task's own to check."""
        state.check_shape()
        require_names(state.joint_names, self.joints, 'joint')
        require_names(state.object_names, self.free_bodies, 'object')
        require_all(state.joint_names, self.joints, 'joint')
        require_all(state.object_names, self.free_bodies, 'object')
        m = self.model
        qpos, qvel = m.qpos0.copy(), np.zeros(m.nv)
        positions = dict(zip(state.joint_names, state.joint_positions))
        velocities = dict(zip(state.joint_names, state.joint_velocities))
        for name, adr, dof, limited, lo, hi, linear in self._joints:
            p, v = float(positions[name]), float(velocities.get(name, 0.0))
            if limited and not lo - self.range_tolerance <= p <= hi + self.range_tolerance:
                shown = f'{p:.4f}' if abs(p) < 1e6 else f'{p:.4g}'
                raise ValueError(f'state: joint {name} = {shown} outside its range [{lo}, {hi}] (joint_positions; '
                                 f'tolerance {self.range_tolerance})')
            limit, unit = (self.max_linear_speed, 'm/s') if linear else (self.max_angular_speed, 'rad/s')
            if abs(v) > limit:
                raise ValueError(f'state: joint {name} moves at {v:.4g} {unit} (joint_velocities), faster than the '
                                 f'limit {limit:g} {unit}')
            qpos[adr], qvel[dof] = p, v
        poses = dict(zip(state.object_names, state.object_poses))
        twists = dict(zip(state.object_names, state.object_twists))
        for name, adr, dof in self._objects:
            pose = np.array(poses[name], dtype=np.float64)
            norm = math.hypot(*pose[3:])
            if abs(norm - 1.0) > QUAT_TOLERANCE:
                raise ValueError(f'state: orientation of {name!r} is not a unit quaternion (object_poses: norm '
                                 f'{norm:.6g}, tolerance {QUAT_TOLERANCE:g})')
            if abs(norm - 1.0) > QUAT_EXACT:
                pose[3:] /= norm
            twist = np.array(twists.get(name, np.zeros(6)), dtype=np.float64)
            for part, limit, unit in ((twist[:3], self.max_linear_speed, 'm/s'),
                                      (twist[3:], self.max_angular_speed, 'rad/s')):
                speed = math.hypot(*part)
                if speed > limit:
                    raise ValueError(f'state: object {name!r} moves at {speed:.4g} {unit} (object_twists), faster '
                                     f'than the limit {limit:g} {unit}')
            qpos[adr:adr + 7], qvel[dof:dof + 6] = pose, twist
        self._check_floor(qpos)
        return qpos, qvel

    def _check_floor(self, qpos: np.ndarray) -> None:
        if not self._floors:
            return
        scratch = self._scratch
        scratch.qpos[:] = qpos
        mujoco.mj_kinematics(self.model, scratch)
        for name in self.free_bodies:
            for g, f in self._geoms[name]:
                _, floor, normal, point = self._floors[f]
                rot = scratch.geom_xmat[g].reshape(3, 3)
                depth = _support(self.model, g, rot, normal) - float(normal @ (scratch.geom_xpos[g] - point))
                if depth > self.floor_tolerance:
                    geom = self.model.geom(g).name or f'geom {g}'
                    raise ValueError(f'state: object {name!r} reaches {depth:.4f} m into the {floor} (object_poses: '
                                     f'{geom}; tolerance {self.floor_tolerance} m)')
