"""The conveyance challenge of the Tendency RL paper (App. C.4) in MuJoCo: models/conveyance/scene.xml.

A gantry crane carries a three-finger gripper (three radial slide fingers) and a 64 x 64 RGB camera looking down
from the carriage. A ball lies on the plane at the centre; four baskets surround it at 0.45 m, and one of them,
drawn at random each episode, is green (the others red). World frame: z up, the ball starts at the origin.

Actions (8, as in the paper: 6 moves and 2 gripper actions): 0 +x, 1 -x, 2 +y, 3 -y, 4 up, 5 down (each moves
the crane's target by `move_step` metres, clipped to the rails), 6 open, 7 close. One action = `substeps`
physics steps of 5 ms (40 ms). Reward 1 iff the ball comes to lie inside the green basket (terminated); a ball
in a red basket ends the episode with 0 (terminated); `max_steps` truncates.

State: joints crane_x, crane_y, crane_z (m) and finger_<i>_joint (m, 0 open .. 0.06 closed); object `ball`
(pose in the world frame); extras target_x, target_y, target_z (the crane's commanded position), grip (0 open,
1 closed), green_basket (0..3) and steps.
"""
import math
from typing import Dict, List

import numpy as np

from trl_sim.mujoco_task import MujocoTask
from trl_sim.task_api import ActionSpec, Step, TaskState, run_policy

ACTIONS = ['+x', '-x', '+y', '-y', 'up', 'down', 'open', 'close']
CRANE = ('crane_x', 'crane_y', 'crane_z')
FINGERS = ('finger_0_joint', 'finger_1_joint', 'finger_2_joint')
BASKETS = 4
BASKET_RADIUS = 0.45
BASKET_INNER = 0.08     # half width inside the walls
BASKET_TOP = 0.10       # wall height
CARRIAGE_HEIGHT = 0.6   # carriage z at crane_z = 0
GREEN, RED = (0.1, 0.8, 0.1, 1.0), (0.75, 0.2, 0.2, 1.0)


def basket_centre(i: int):
    a = i * math.pi / 2 + math.pi / 4
    return BASKET_RADIUS * math.cos(a), BASKET_RADIUS * math.sin(a)


class Conveyance(MujocoTask):
    scene = 'conveyance'
    camera = 'gripper_cam'
    base_body, end_effector = '', 'carriage'  # the rails are fixed: base_link is the world origin
    joints = CRANE + FINGERS
    free_bodies = ('ball',)
    substeps = 8

    def __init__(self, image_size: int = 64, max_steps: int = 400, move_step: float = 0.02):
        super().__init__(image_size, max_steps, 'rgb8')
        self.name = 'conveyance'
        self.action_spec = ActionSpec(len(ACTIONS), list(ACTIONS))
        self.move_step = move_step
        self.target = np.zeros(3)
        self.grip = 0
        self.green = 0
        self._ranges = np.array([self.model.jnt_range[self.model.joint(j).id] for j in CRANE])
        self._basket_geoms = [[g for g in range(self.model.ngeom)
                               if (self.model.geom(g).name or '').startswith(f'basket_{i}_')] for i in range(BASKETS)]
        for geoms in self._basket_geoms:
            self.model.geom_matid[geoms] = -1  # a material's colour would hide the per-episode geom_rgba

    # ------------------------------------------------------------------------------ extras
    def extras(self) -> Dict[str, float]:
        return {'target_x': float(self.target[0]), 'target_y': float(self.target[1]),
                'target_z': float(self.target[2]), 'grip': float(self.grip), 'green_basket': float(self.green),
                'steps': float(self.steps)}

    def check_extras(self, values):
        super().check_extras(values)
        if values['grip'] not in (0.0, 1.0):
            raise ValueError(f"state: grip = {values['grip']} must be 0 (open) or 1 (closed)")
        if values['green_basket'] not in range(BASKETS):
            raise ValueError(f"state: green_basket = {values['green_basket']} must be one of 0..{BASKETS - 1}")
        for i, axis in enumerate('xyz'):
            lo, hi = self._ranges[i]
            if not lo <= values[f'target_{axis}'] <= hi:
                raise ValueError(f'state: target_{axis} = {values[f"target_{axis}"]} outside [{lo}, {hi}]')

    def apply_extras(self, values):
        super().apply_extras(values)
        self.target = np.array([values['target_x'], values['target_y'], values['target_z']])
        self.grip, self.green = int(values['grip']), int(values['green_basket'])
        for i, geoms in enumerate(self._basket_geoms):
            self.model.geom_rgba[geoms] = GREEN if i == self.green else RED
        self._set_ctrl()

    def _set_ctrl(self):
        self.data.ctrl[:3] = self.target
        self.data.ctrl[3:6] = 0.06 * self.grip

    # ------------------------------------------------------------------------------ episode
    def initial_state(self, rng) -> TaskState:
        x, y = rng.uniform(-0.3, 0.3, size=2)
        return self.state_with({'crane_x': x, 'crane_y': y, 'crane_z': 0.0, **{f: 0.0 for f in FINGERS}},
                               {'ball': [0.0, 0.0, 0.04, 1.0, 0.0, 0.0, 0.0]},
                               {'target_x': x, 'target_y': y, 'target_z': 0.0, 'grip': 0.0,
                                'green_basket': float(rng.integers(BASKETS)), 'steps': 0.0})

    def ball_basket(self):
        """Index of the basket the ball lies in, or None."""
        bx, by, bz = self.data.body('ball').xpos
        if bz > BASKET_TOP:
            return None
        for i in range(BASKETS):
            cx, cy = basket_centre(i)
            if abs(bx - cx) < BASKET_INNER and abs(by - cy) < BASKET_INNER:
                return i
        return None

    def step(self, action) -> Step:
        a = self.action_spec.check(action)
        if a < 6:
            axis, sign = divmod(a, 2)
            self.target[axis] = np.clip(self.target[axis] + (-1 if sign else 1) * self.move_step,
                                        *self._ranges[axis])
        else:
            self.grip = 1 if a == 7 else 0
        self._set_ctrl()

        def outcome():  # any basket ends the episode; only the green one pays
            basket = self.ball_basket()
            return basket is not None, 1.0 if basket == self.green else 0.0
        return self.advance(outcome)


def scripted_action(task: Conveyance) -> int:
    """A closed-loop solver over observable state: over the ball, down, close, up, over the green basket, open."""
    d = task.data
    ball, carriage = d.body('ball').xpos, d.body('carriage').xpos
    finger = float(np.mean([d.qpos[a] for a in task._joint_adr[3:]]))
    # fingers sit 7.5 cm from the axis: a carried ball may trail the carriage by a few cm
    ball_between = np.hypot(*(ball[:2] - carriage[:2])) < 0.06 and carriage[2] - ball[2] < 0.15

    def move_to(xy):
        error = np.asarray(xy) - task.target[:2]
        axis = int(np.argmax(np.abs(error)))
        return 2 * axis + (0 if error[axis] > 0 else 1)

    def at(xy, tolerance=task.move_step / 2):
        return np.abs(np.asarray(xy) - task.target[:2]).max() <= tolerance

    if task.grip == 0:
        if not at(ball[:2], 0.015 if carriage[2] < 0.35 else task.move_step / 2):
            return 4 if carriage[2] < 0.35 else move_to(ball[:2])  # travel high, clear of the baskets
        if carriage[2] > 0.105:
            return 5
        return 7
    if finger < 0.02:
        return 7                                   # still closing
    if not ball_between or finger > 0.055:
        return 6                                   # closed on nothing: open and try again
    if carriage[2] < 0.35 and not at(basket_centre(task.green)):
        return 4                                   # lift clear of the basket walls
    if not at(basket_centre(task.green)):
        return move_to(basket_centre(task.green))
    speed = np.abs(d.qvel[task._joint_dof[:2]]).max()
    if np.abs(carriage[:2] - basket_centre(task.green)).max() > 0.02 or speed > 0.05:
        return 7                                   # arrived on the rails, not yet in fact: hold and wait
    return 6                                       # over the green basket and still: let go


def solve(task: Conveyance, budget: int = 400) -> List[Step]:
    return run_policy(task, scripted_action, budget)


def make(seed=None, max_steps=None) -> Conveyance:
    """The registry's factory (trl_sim.tasks): a Conveyance, reset with `seed`."""
    task = Conveyance(max_steps=max_steps) if max_steps else Conveyance()
    task.reset(seed)
    return task
