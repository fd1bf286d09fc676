"""A driver with one deliberate fault, for `trl driver check`'s tests: the real sim_node environment server
(trl_sim.ros.env_server.EnvServer) over a 7 x 7 maze whose task breaks one rule of the contract.

Faults: 'accepts_bad_action' (an out-of-range action is clamped, not refused), 'moves_on_refusal' (an
out-of-range action moves the agent, then is refused), 'both_flags' (the episode's last step is terminated and
truncated), 'bad_shape' (8 x 8 images where the task spec says 9 x 9), 'no_round_trip' (set_state ignores the
cell), 'accepts_inf' (set_state takes an infinite extra, as 0), 'never_ends' (no truncation at max_steps),
'unknown_counter' (the task spec names an episode counter, 'elapsed', its states do not have)."""
import numpy as np

from helpers.thread_node import ThreadNode
from trl_common.task_types import ActionSpec
from trl_sim.maze import Maze

FAULTS = ('accepts_bad_action', 'moves_on_refusal', 'both_flags', 'bad_shape', 'no_round_trip', 'accepts_inf',
          'never_ends', 'unknown_counter')


class _FaultyActions(ActionSpec):
    """The action check (the server calls it before stepping): clamps an out-of-range action, or moves the
    agent before it refuses one."""

    def __init__(self, maze, fault):
        super().__init__(maze.action_spec.num_actions, maze.action_spec.names)
        self.maze, self.fault = maze, fault

    def check(self, action) -> int:
        if self.fault == 'accepts_bad_action':
            return min(int(action), self.num_actions - 1)
        if self.fault == 'moves_on_refusal' and int(action) >= self.num_actions:
            Maze.step(self.maze, 1)
        return super().check(action)


class FaultyMaze(Maze):
    def __init__(self, fault):
        super().__init__(7, max_steps=30, layout_seed=3)
        self.fault = fault
        self.action_spec = _FaultyActions(self, fault)
        if fault == 'unknown_counter':
            self.episode_counters = ('elapsed',)

    def step(self, action):
        result = super().step(action)
        if self.fault == 'both_flags' and result.truncated:
            result.terminated = True
        if self.fault == 'never_ends':
            result.truncated = False
        return result

    def observe(self):
        view = super().observe()
        return view[:8, :8].copy() if self.fault == 'bad_shape' else view

    def set_state(self, state):
        if self.fault == 'no_round_trip':
            return self.observe()
        if self.fault == 'accepts_inf':
            values = [0.0 if not np.isfinite(v) else v for v in state.extra_values]
            state = type(state)(state.joint_names, state.joint_positions, state.joint_velocities,
                                state.object_names, state.object_poses, state.extra_names, values,
                                state.object_twists)
        return super().set_state(state)


class BrokenDriver(ThreadNode):
    """The driver at `{namespace}/driver` (its four services and latched ~/task_spec)."""

    def __init__(self, namespace: str, fault: str):
        assert fault in FAULTS, fault
        from trl_sim.ros.env_server import EnvServer
        super().__init__('driver', namespace=namespace)
        self.prefix = f'{namespace}/driver'
        self.server = EnvServer(self.node, FaultyMaze(fault), '', 'world', False)
        self.start(f'broken driver {self.prefix}')
