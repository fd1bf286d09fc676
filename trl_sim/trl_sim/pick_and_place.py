"""The recurrent pick-and-place task of the Tendency RL paper (App. C.5) in MuJoCo: models/pick_and_place/.

A mobile agent (planar x, y, yaw) carries an electromagnet 15 cm in front of it and a first-person camera
giving 160 x 32 RGB images (a wide 117-degree view stands in for the paper's panorama: MuJoCo cameras are
pinhole). Three plates lie on the plane; the goal is one straight stack of all three.

Actions (6): 0 turn left, 1 turn right (`turn_step` rad), 2 forward, 3 backward (`move_step` m along the
heading), 4 magnet on, 5 magnet off. Charging the magnet attracts one plate, the top plate under the magnet
(centre within `magnet_reach` m horizontally), and lifts it to 12 cm; releasing drops it. One action =
`substeps` physics steps of 5 ms (50 ms). Reward 1 iff every plate's centre lies within `stack_tolerance` of
the bottom plate's and no plate is held (terminated); `max_steps` truncates.

State: joints agent_x, agent_y (m), agent_yaw (rad); objects plate_0 .. plate_2; extras target_x, target_y,
target_yaw (the agent's commanded pose), held (index of the plate on the magnet, -1 for none), steps.

The scripted solver plans on the commanded pose (planning on the lagging actual pose makes the target dither
around the goal and the agent never rests), switches the magnet only at rest, and waits for a dropped plate to
land ("magnet off" with nothing held is a no-op).
"""
from typing import Dict, List, Optional

import numpy as np

from trl_sim.mujoco_task import MujocoTask, success_outcome
from trl_sim.task_api import ActionSpec, Step, TaskState, run_policy  # noqa: F401 (TaskState: initial_state's type)

ACTIONS = ['turn left', 'turn right', 'forward', 'backward', 'magnet on', 'magnet off']
AGENT = ('agent_x', 'agent_y', 'agent_yaw')
PLATES = ('plate_0', 'plate_1', 'plate_2')
PLATE_HALF = 0.01
CARRY_HEIGHT = 0.12  # plate centre height while held (above a full stack)
AGENT_HEIGHT = 0.1   # the agent body's z
ARENA = 1.2          # |x|, |y| limit of the agent's target
YAW_LIMIT = 50.0     # rad, the yaw joint's range


class PickAndPlace(MujocoTask):
    scene = 'pick_and_place'
    camera = 'panorama'
    base_body, end_effector = 'agent', 'magnet'
    joints = AGENT
    free_bodies = PLATES
    substeps = 10
    # A dropped plate sinks up to 5.5 cm into the floor for a moment (4.3 cm seen at control steps, over 30 seeded
    # drops) before the floor throws it back: MuJoCo 4.0.1's plane-cylinder collision misjudges about one level
    # plate pose in five (axis off vertical by rounding only: false contacts 2 cm above the floor, none 1 cm into
    # it). set_state must take such states back (the curriculum's random walks reach them), so the floor check
    # here only catches plates placed far too low.
    floor_tolerance = 0.08

    def __init__(self, image_size=(160, 32), max_steps: int = 1500, move_step: float = 0.03,
                 turn_step: float = np.pi / 18, magnet_reach: float = 0.05, stack_tolerance: float = 0.04):
        super().__init__(image_size, max_steps, 'rgb8')
        self.name = 'pick_and_place'
        self.action_spec = ActionSpec(len(ACTIONS), list(ACTIONS))
        self.move_step, self.turn_step = move_step, turn_step
        self.magnet_reach, self.stack_tolerance = magnet_reach, stack_tolerance
        self.target = np.zeros(3)
        self.held = -1
        self._welds = [self.model.equality(f'magnet_plate_{i}').id for i in range(len(PLATES))]

    # ------------------------------------------------------------------------------ extras
    def extras(self) -> Dict[str, float]:
        return {'target_x': float(self.target[0]), 'target_y': float(self.target[1]),
                'target_yaw': float(self.target[2]), 'held': float(self.held), 'steps': float(self.steps)}

    def check_extras(self, values):
        super().check_extras(values)
        if values['held'] not in [-1.0] + [float(i) for i in range(len(PLATES))]:
            raise ValueError(f"state: held = {values['held']} must be -1 (none) or a plate index 0..{len(PLATES) - 1}")
        if abs(values['target_yaw']) > YAW_LIMIT:
            raise ValueError(f"state: target_yaw = {values['target_yaw']} outside [-{YAW_LIMIT}, {YAW_LIMIT}]")
        for axis in ('x', 'y'):
            if abs(values[f'target_{axis}']) > ARENA:
                raise ValueError(f'state: target_{axis} = {values[f"target_{axis}"]} outside [-{ARENA}, {ARENA}]')

    def apply_extras(self, values):
        super().apply_extras(values)
        self.target = np.array([values['target_x'], values['target_y'], values['target_yaw']])
        self._hold(int(values['held']))
        self.data.ctrl[:3] = self.target

    def _hold(self, plate: int) -> None:
        """Switch the magnet: weld `plate` under the magnet at carry height, or release everything (-1)."""
        self.held = plate
        for i, eq in enumerate(self._welds):
            self.data.eq_active[eq] = int(i == plate)
        if plate >= 0:  # the weld's target pose: plate centre under the magnet, lifted, level
            self.model.eq_data[self._welds[plate], 3:10] = [0.15, 0.0, CARRY_HEIGHT - AGENT_HEIGHT, 1, 0, 0, 0]

    # ------------------------------------------------------------------------------ episode
    def initial_state(self, rng) -> TaskState:
        plates, positions = {}, []
        while len(positions) < len(PLATES):  # scattered, at least 25 cm apart
            p = rng.uniform(-0.8, 0.8, size=2)
            if all(np.hypot(*(p - q)) > 0.25 for q in positions):
                positions.append(p)
        for name, (x, y) in zip(PLATES, positions):
            plates[name] = [float(x), float(y), PLATE_HALF, 1.0, 0.0, 0.0, 0.0]
        x, y, yaw = rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-np.pi, np.pi)
        return self.state_with({'agent_x': x, 'agent_y': y, 'agent_yaw': yaw}, plates,
                               {'target_x': x, 'target_y': y, 'target_yaw': yaw, 'held': -1.0, 'steps': 0.0})

    def magnet_xy(self) -> np.ndarray:
        return self.data.site('magnet').xpos[:2].copy()

    def plate_under_magnet(self) -> Optional[int]:
        """The top plate whose centre is within reach of the magnet, horizontally."""
        m = self.magnet_xy()
        near = [(self.data.body(p).xpos[2], i) for i, p in enumerate(PLATES)
                if np.hypot(*(self.data.body(p).xpos[:2] - m)) < self.magnet_reach]
        return max(near)[1] if near else None

    def stacked(self) -> bool:
        if self.held >= 0:
            return False
        xy = np.array([self.data.body(p).xpos[:2] for p in PLATES])
        z = np.array([self.data.body(p).xpos[2] for p in PLATES])
        base = xy[int(np.argmin(z))]
        return bool((np.hypot(*(xy - base).T) < self.stack_tolerance).all() and z.max() < 6 * PLATE_HALF + 0.01)

    def step(self, action) -> Step:
        a = self.action_spec.check(action)
        if a in (0, 1):  # the yaw joint allows 8 turns each way (scene.xml): a target beyond is clipped
            self.target[2] = np.clip(self.target[2] + (self.turn_step if a == 0 else -self.turn_step), -YAW_LIMIT,
                                     YAW_LIMIT)
        elif a in (2, 3):
            heading = np.array([np.cos(self.target[2]), np.sin(self.target[2])])
            self.target[:2] = np.clip(self.target[:2] + (1 if a == 2 else -1) * self.move_step * heading,
                                      -ARENA, ARENA)
        elif a == 4 and self.held < 0:
            plate = self.plate_under_magnet()
            if plate is not None:
                self._hold(plate)
        elif a == 5:
            self._hold(-1)
        self.data.ctrl[:3] = self.target
        return self.advance(lambda: success_outcome(self.stacked()))


def scripted_action(task: PickAndPlace) -> int:
    """Carry plate 1, then plate 2, onto plate 0: face the goal, drive until the magnet is over it, switch."""
    d = task.data
    base = d.body('plate_0').xpos[:2]
    falling = any(d.body(p).xpos[2] > 6 * PLATE_HALF + 0.01 for i, p in enumerate(PLATES) if i != task.held)
    if task.held < 0 and falling:
        return 5  # magnet off with nothing held: wait for the dropped plate to land
    if task.held >= 0:
        goal = base
    else:
        loose = [i for i in (1, 2) if np.hypot(*(d.body(PLATES[i]).xpos[:2] - base)) >= task.stack_tolerance]
        if not loose:
            return 5
        goal = d.body(PLATES[loose[0]]).xpos[:2]
    # plan on the commanded pose (where the magnet will be once the servos settle), not the lagging actual one
    heading = np.array([np.cos(task.target[2]), np.sin(task.target[2])])
    magnet = task.target[:2] + 0.15 * heading
    still = np.abs(d.qvel[task._joint_dof]).max() < 0.05
    if np.hypot(*(goal - magnet)) < 0.025:
        if not still:
            return 5 if task.held < 0 else 4  # a no-op either way: let the servos settle first
        return 5 if task.held >= 0 else 4
    to_goal = goal - task.target[:2]
    distance = np.hypot(*to_goal) - 0.15
    bearing = np.arctan2(to_goal[1], to_goal[0]) - task.target[2]
    bearing = (bearing + np.pi) % (2 * np.pi) - np.pi
    if abs(bearing) > task.turn_step / 2:
        return 0 if bearing > 0 else 1
    return 2 if distance > 0 else 3


def solve(task: PickAndPlace, budget: int = 1500) -> List[Step]:
    return run_policy(task, scripted_action, budget)


def make(seed=None, max_steps=None) -> PickAndPlace:
    """The registry's factory (trl_sim.tasks): a PickAndPlace, reset with `seed`."""
    task = PickAndPlace(max_steps=max_steps) if max_steps else PickAndPlace()
    task.reset(seed)
    return task
