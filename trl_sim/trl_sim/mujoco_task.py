"""The shared part of the MuJoCo tasks: a scene.xml from models/<task>/, a named camera rendered headless, a
control period of several physics steps, and the resettable state (named hinge/slide joints, named free bodies,
task extras) that maps onto trl_msgs/TaskState.

Exactness: the constraint solver's warm start is disabled, so the dynamics depend only on the state (with it, a
restored state would diverge from the original at the last bit); and after every control step the kinematics are
recomputed (mj_forward), so the rendered image belongs to the state that get_state reports.

set_state validates everything before it touches MjData (trl_sim.state_checks: non-finite values, names given
twice, unknown or missing, joints outside their ranges, speeds above the limits, non-unit quaternions, objects in
the floor), so a refused state leaves the simulation as it was; get_state -> set_state reproduces the next
observation bit for bit (positions, velocities, actuator targets and task extras are all part of the state).
Any MuJoCo warning during a step raises: a task that silently goes unstable would teach the learner nonsense.
"""
import pathlib
from typing import Dict, List, Optional, Sequence

import mujoco
import numpy as np

from trl_sim import camera_model, state_checks, task_frames
from trl_sim.state_checks import RANGE_TOLERANCE  # noqa: F401 (where it was defined before state_checks)
from trl_sim.task_api import ObservationSpec, Step, Task, TaskState, check_seed, require_names

MODELS = pathlib.Path(__file__).resolve().parent / 'models'


def success_outcome(done: bool):
    """The usual `advance` outcome: the goal reached ends the episode with reward 1."""
    return done, 1.0 if done else 0.0


class MujocoTask(Task):
    scene: str                   # folder name under models/
    camera: str                  # camera name in scene.xml
    joints: Sequence[str]        # joints of the robot, in TaskState order
    free_bodies: Sequence[str]   # bodies with a free joint, in TaskState order
    substeps: int                # physics steps per control step
    # TF (trl_sim.task_frames): the robot's base body ('' = the world origin) and its end effector (a site or
    # body)
    base_body: str = ''
    end_effector: str = ''
    # what set_state refuses (trl_sim.state_checks explains each default); a task may set its own
    range_tolerance: float = state_checks.RANGE_TOLERANCE      # rad or m past a limited joint's range
    max_linear_speed: float = state_checks.MAX_LINEAR_SPEED    # m/s, slide joints and objects
    max_angular_speed: float = state_checks.MAX_ANGULAR_SPEED  # rad/s, hinge joints and objects
    floor_tolerance: float = state_checks.FLOOR_TOLERANCE      # m an object's geoms may reach into the floor
    # False: step() and set_state() return observation None and leave the drawing to the caller (a
    # trl_sim.task_batch.TaskBatch draws E tasks' views at once); observe() always draws
    render_observations: bool = True

    def __init__(self, image_size: int = 64, max_steps: int = 500, encoding: str = 'rgb8'):
        self.model = mujoco.MjModel.from_xml_path(str(MODELS / self.scene / 'scene.xml'))
        self.model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_WARMSTART
        self.data = mujoco.MjData(self.model)
        self.width, self.height = self._image_size(image_size)
        self.model.vis.global_.offwidth = max(self.model.vis.global_.offwidth, self.width)
        self.model.vis.global_.offheight = max(self.model.vis.global_.offheight, self.height)
        self.renderer = mujoco.Renderer(self.model, height=self.height, width=self.width)
        if encoding == 'depth':
            self.renderer.enable_depth_rendering()
        self.encoding = encoding
        self.observation_encoding = encoding  # rgb8 | depth: what the learner's networks take
        shape = (self.height, self.width, 3) if encoding == 'rgb8' else (self.height, self.width)
        self.observation_spec = ObservationSpec(shape, 'uint8' if encoding == 'rgb8' else 'float32',
                                                'rgb8' if encoding == 'rgb8' else '32FC1')
        self.max_steps = int(max_steps)
        self.rng = np.random.default_rng()
        self._joint_adr = [self.model.jnt_qposadr[self.model.joint(n).id] for n in self.joints]
        self._joint_dof = [self.model.jnt_dofadr[self.model.joint(n).id] for n in self.joints]
        self._free_adr = [self.model.jnt_qposadr[self.model.body(b).jntadr[0]] for b in self.free_bodies]
        self._free_dof = [self.model.jnt_dofadr[self.model.body(b).jntadr[0]] for b in self.free_bodies]
        self.checks = state_checks.StateChecks(self.model, self.joints, self.free_bodies, self.range_tolerance,
                                               self.max_linear_speed, self.max_angular_speed, self.floor_tolerance)
        self.steps = 0

    def camera_info(self) -> Dict[str, object]:
        """sensor_msgs/CameraInfo's calibration of the observation camera (trl_sim.camera_model)."""
        fovy = float(self.model.cam_fovy[self.model.camera(self.camera).id])
        return camera_model.camera_info_fields(fovy, self.width, self.height)

    def frames(self):
        """The TF frames of the current state (trl_sim.task_frames): moving ones, static ones."""
        return task_frames.moving_frames(self), task_frames.static_frames()

    @property
    def control_period_s(self) -> float:
        """Simulated seconds per step (the physics timestep times substeps): the sim node's /clock advances by
        this much per lock-step."""
        return float(self.model.opt.timestep * self.substeps)

    @property
    def depth_far(self) -> float:
        """The depth camera's far plane in metres (MuJoCo's zfar is in units of the model's extent)."""
        return float(self.model.vis.map.zfar * self.model.stat.extent)

    def _image_size(self, size):
        return (size, size) if isinstance(size, int) else size

    # ------------------------------------------------------------------ task-specific hooks
    def extras(self) -> Dict[str, float]:
        """Task extras in TaskState order: targets, flags, counters."""
        return {'steps': float(self.steps)}

    def apply_extras(self, values: Dict[str, float]) -> None:
        self.steps = int(values.get('steps', 0))

    def check_extras(self, values: Dict[str, float]) -> None:
        steps = values.get('steps', 0)
        # max_steps itself is the count after an episode's last step, which get_state reports: it comes back
        if steps != int(steps) or not 0 <= steps <= self.max_steps:
            raise ValueError(f'state: steps = {steps} must be an integer in [0, {self.max_steps}]')

    # ------------------------------------------------------------------ rendering and physics
    def observe(self) -> np.ndarray:
        self.renderer.update_scene(self.data, camera=self.camera)
        img = self.renderer.render()
        return img.astype(np.float32) if self.encoding == 'depth' else img

    def _observation(self) -> Optional[np.ndarray]:
        return self.observe() if self.render_observations else None

    def simulate(self) -> None:
        before = self.data.warning.number.copy()
        mujoco.mj_step(self.model, self.data, nstep=self.substeps)
        mujoco.mj_forward(self.model, self.data)  # mj_step leaves poses one substep behind qpos
        if (self.data.warning.number > before).any():
            kinds = [mujoco.mjtWarning(i).name for i in np.flatnonzero(self.data.warning.number > before)]
            raise RuntimeError(f'{self.name}: MuJoCo warning(s) {kinds} at step {self.steps}')

    def advance(self, outcome) -> Step:
        """The end of every step: simulate one control period, count it, judge it. `outcome()` returns
        (terminated, task reward) for the new state; the step limit truncates a non-terminal episode."""
        self.simulate()
        self.steps += 1
        terminated, reward = outcome()
        truncated = not terminated and self.steps >= self.max_steps
        return Step(self._observation(), {'task': float(reward)}, bool(terminated), truncated)

    # ------------------------------------------------------------------ state
    def get_state(self) -> TaskState:
        d = self.data
        poses = [d.qpos[a:a + 7].tolist() for a in self._free_adr]
        # a free joint's qvel is [linear (world frame), angular (body frame)]: stored as MuJoCo holds it
        twists = [d.qvel[v:v + 6].tolist() for v in self._free_dof]
        extras = self.extras()
        return TaskState(list(self.joints), [float(d.qpos[a]) for a in self._joint_adr],
                         [float(d.qvel[a]) for a in self._joint_dof], list(self.free_bodies), poses,
                         list(extras), list(extras.values()), twists)

    def set_state(self, state: TaskState) -> np.ndarray:
        qpos, qvel = self.checks.check(state)  # ValueError naming the field; MjData untouched
        require_names(state.extra_names, list(self.extras()), 'extra')
        state_checks.require_all(state.extra_names, list(self.extras()), 'extra')
        extras = dict(zip(state.extra_names, state.extra_values))
        self.check_extras(extras)
        # validated: now apply, all of it
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:], self.data.qvel[:] = qpos, qvel
        self.apply_extras(extras)
        mujoco.mj_forward(self.model, self.data)
        return self._observation()

    def reset(self, seed: Optional[int] = None) -> np.ndarray:
        seed = check_seed(seed)
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        return self.set_state(self.initial_state(self.rng))

    def initial_state(self, rng: np.random.Generator) -> TaskState:
        raise NotImplementedError

    def state_with(self, joints: Dict[str, float], objects: Dict[str, List[float]], extras: Dict[str, float]):
        """A full TaskState from partial values (the rest from the current state), for solvers and keyframes."""
        current = self.get_state()
        pos = dict(zip(current.joint_names, current.joint_positions))
        pos.update(joints)
        obj = dict(zip(current.object_names, current.object_poses))
        obj.update(objects)
        ext = dict(zip(current.extra_names, current.extra_values))
        ext.update(extras)
        return TaskState(list(self.joints), [pos[j] for j in self.joints], [0.0] * len(self.joints),
                         list(self.free_bodies), [obj[b] for b in self.free_bodies], list(ext), list(ext.values()),
                         [[0.0] * 6 for _ in self.free_bodies])
