"""The grasping task of the Tendency RL paper (App. C.3) in MuJoCo: models/grasp/scene.xml.

A 6-DOF arm with UR5e kinematics (joint names shoulder_pan_joint .. wrist_3_joint, Menagerie's link offsets
and limits) carries a two-finger gripper; a camera between the fingers gives 64 x 64 depth images (32FC1,
metres). World frame: z up, arm base at the origin on the plane; the cube (5 cm) lies on the plane.

Actions (7): 0 +x, 1 -x, 2 +y, 3 -y, 4 +z, 5 -z move the tool-centre-point target by `move_step` metres
("poses of joints mapped into 3D coordinates": each target is turned into joint targets by damped least-squares
inverse kinematics that also holds the gripper pointing down); 6 grasp closes the jaws (they stay closed for
the rest of the episode). One action = `substeps` physics steps of 2 ms (40 ms). Reward 1 iff the cube is held
between both fingers and off the plane (terminated); `max_steps` truncates.

State: the six arm joints and finger_left_joint / finger_right_joint (m, 0 open .. 0.04 closed); object `cube`;
extras target_x, target_y, target_z (the TCP target, m), grip (0 open, 1 closed), steps.
"""
from typing import Dict, List

import mujoco
import numpy as np

from trl_sim.mujoco_task import MujocoTask, success_outcome
from trl_sim.task_api import ActionSpec, Step, TaskState, run_policy

ACTIONS = ['+x', '-x', '+y', '-y', '+z', '-z', 'grasp']
ARM = ('shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint', 'wrist_1_joint', 'wrist_2_joint',
       'wrist_3_joint')
FINGERS = ('finger_left_joint', 'finger_right_joint')
HOME = np.array([-1.5708, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])  # Menagerie's "home" keyframe
CUBE_HALF = 0.025
# Where the TCP target may go: a box above the plane, in reach, tips clear of the plane.
WORKSPACE = np.array([[0.30, 0.65], [-0.15, 0.40], [0.03, 0.45]])


class Grasp(MujocoTask):
    scene = 'grasp'
    camera = 'depth_cam'
    base_body, end_effector = 'base', 'tcp'
    joints = ARM + FINGERS
    free_bodies = ('cube',)
    substeps = 20

    def __init__(self, image_size: int = 64, max_steps: int = 300, move_step: float = 0.02):
        super().__init__(image_size, max_steps, 'depth')
        self.name = 'grasp'
        self.action_spec = ActionSpec(len(ACTIONS), list(ACTIONS))
        self.move_step = move_step
        self.target = np.zeros(3)
        self.grip = 0
        self._ik = mujoco.MjData(self.model)  # scratch data: IK never disturbs the simulation
        self._tcp = self.model.site('tcp').id
        self._ik.qpos[:6] = HOME
        mujoco.mj_forward(self.model, self._ik)
        self._down = self._ik.site_xmat[self._tcp].reshape(3, 3).copy()  # orientation to hold
        self.arm_targets = HOME.copy()
        self._finger_geoms = {self.model.geom(g).id for g in ('finger_left_geom', 'finger_right_geom')}
        self._cube_geom = self.model.geom('cube_geom').id

    # ------------------------------------------------------------------------------ IK
    def inverse_kinematics(self, target: np.ndarray, seed: np.ndarray, iterations: int = 30) -> np.ndarray:
        """Joint angles that put the TCP at `target`, pointing down (damped least squares from `seed`)."""
        q = seed.copy()
        jacp, jacr = np.zeros((3, self.model.nv)), np.zeros((3, self.model.nv))
        for _ in range(iterations):
            self._ik.qpos[:6] = q
            mujoco.mj_fwdPosition(self.model, self._ik)
            pos = self._ik.site_xpos[self._tcp]
            rot = self._ik.site_xmat[self._tcp].reshape(3, 3)
            err = np.concatenate([target - pos, 0.5 * sum(np.cross(rot[:, i], self._down[:, i]) for i in range(3))])
            if np.abs(err).max() < 1e-5:
                break
            mujoco.mj_jacSite(self.model, self._ik, jacp, jacr, self._tcp)
            jac = np.vstack([jacp, jacr])[:, :6]
            q = q + jac.T @ np.linalg.solve(jac @ jac.T + 1e-4 * np.eye(6), err)
        return q

    # ------------------------------------------------------------------------------ extras
    def extras(self) -> Dict[str, float]:
        return {'target_x': float(self.target[0]), 'target_y': float(self.target[1]),
                'target_z': float(self.target[2]), 'grip': float(self.grip), 'steps': float(self.steps)}

    def check_extras(self, values):
        super().check_extras(values)
        if values['grip'] not in (0.0, 1.0):
            raise ValueError(f"state: grip = {values['grip']} must be 0 (open) or 1 (closed)")
        for i, axis in enumerate('xyz'):
            lo, hi = WORKSPACE[i]
            if not lo - 1e-9 <= values[f'target_{axis}'] <= hi + 1e-9:
                raise ValueError(f'state: target_{axis} = {values[f"target_{axis}"]} outside [{lo}, {hi}]')

    def apply_extras(self, values):
        super().apply_extras(values)
        self.target = np.array([values['target_x'], values['target_y'], values['target_z']])
        self.grip = int(values['grip'])
        # Joint targets follow from the TCP target, solved from the arm's current joints (deterministic).
        self.arm_targets = self.inverse_kinematics(self.target, self.data.qpos[self._joint_adr[:6]].copy())
        self._set_ctrl()

    def _set_ctrl(self):
        self.data.ctrl[:6] = self.arm_targets
        self.data.ctrl[6:8] = 0.04 * self.grip

    # ------------------------------------------------------------------------------ episode
    def initial_state(self, rng) -> TaskState:
        target = rng.uniform(WORKSPACE[:, 0], [0.6, 0.35, 0.35])
        target[2] = max(target[2], 0.15)
        q = self.inverse_kinematics(target, HOME)
        return self.state_with({**dict(zip(ARM, q)), **{f: 0.0 for f in FINGERS}},
                               {'cube': [0.49, 0.134, CUBE_HALF, 1.0, 0.0, 0.0, 0.0]},
                               {'target_x': target[0], 'target_y': target[1], 'target_z': target[2], 'grip': 0.0,
                                'steps': 0.0})

    def cube_held(self) -> bool:
        touching = set()
        for c in self.data.contact[:self.data.ncon]:
            pair = {c.geom1, c.geom2}
            if self._cube_geom in pair:
                touching |= pair & self._finger_geoms
        return touching == self._finger_geoms and self.data.body('cube').xpos[2] > CUBE_HALF + 0.02

    def step(self, action) -> Step:
        a = self.action_spec.check(action)
        if a < 6:
            axis, sign = divmod(a, 2)
            moved = self.target.copy()
            moved[axis] = np.clip(moved[axis] + (-1 if sign else 1) * self.move_step, *WORKSPACE[axis])
            if not np.array_equal(moved, self.target):
                self.target = moved
                self.arm_targets = self.inverse_kinematics(self.target, self.arm_targets)
        else:
            self.grip = 1
        self._set_ctrl()
        return self.advance(lambda: success_outcome(self.cube_held()))


def scripted_action(task: Grasp) -> int:
    """Over the cube, down to it, grasp, lift."""
    cube = task.data.body('cube').xpos
    if task.grip == 0:
        error = cube[:2] - task.target[:2]
        if np.abs(error).max() > task.move_step / 2:
            axis = int(np.argmax(np.abs(error)))
            return 2 * axis + (0 if error[axis] > 0 else 1)
        tcp = task.data.site('tcp').xpos
        # Down to the lowest target (3 cm: the fingertips straddle the cube's centre); at the bottom of the
        # workspace "-z" is clipped, so it doubles as "wait for the arm to arrive".
        if tcp[2] > WORKSPACE[2, 0] + 0.004:
            return 5
        return 6
    fingers = np.mean([task.data.qpos[a] for a in task._joint_adr[6:]])
    if fingers < 0.015:
        return 6  # still closing
    return 4


def solve(task: Grasp, budget: int = 300) -> List[Step]:
    return run_policy(task, scripted_action, budget)


def make(seed=None, max_steps=None) -> Grasp:
    """The registry's factory (trl_sim.tasks): a Grasp, reset with `seed`."""
    task = Grasp(max_steps=max_steps) if max_steps else Grasp()
    task.reset(seed)
    return task
