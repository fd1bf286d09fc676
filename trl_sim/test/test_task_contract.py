"""Every task keeps the same contract (task_contract.TaskContract): reset, step, the step limit, stepping after
the end, get_state / set_state and the run after it, bad input, the curriculum's random walks. One small class
per task says what is particular to it."""
from trl_sim import conveyance, grasp, pick_and_place
from trl_sim.keyframe_files import load_keyframes
from trl_sim.maze import solve as solve_maze
from trl_sim.tasks import make_task

from task_contract import TaskContract


class _MazeContract(TaskContract):
    """The Maze: reset is the fixed task start (the seed is only "kept for the common API")."""

    size, layout_seed = 7, None
    randomised_reset = False
    hold_action = 1  # S: the exit is on the south edge, so S keeps the agent on it

    def make_object_under_test(self, max_steps=None):
        return make_task(f'maze{self.size}', seed=self.layout_seed, max_steps=max_steps)

    def scripted_action(self, task):
        return (solve_maze(task) or [self.hold_action])[0]  # at the exit: stay

    def reach_termination(self, task):
        task.reset()
        steps = [task.step(a) for a in solve_maze(task)]
        return steps[-1]


class TestMaze7Contract(_MazeContract):
    # the exit is 6 moves from the start: no 5-step episode can end before the limit
    scripted_steps = 7  # half way along the 14-step shortest path


class TestGeneratedMazeContract(_MazeContract):
    size, layout_seed = 9, 5
    short_max_steps = 7  # the exit is >= 8 moves from the start
    scripted_steps = 7


class TestMaze40Contract(_MazeContract):
    size = 40
    short_max_steps = 20
    scripted_steps = 30


class TestGraspContract(TaskContract):
    # The IK joint targets are not part of the state: set_state solves them again from the arm's joints, so the
    # run after it differs from the original at ~1e-11 (measured 1.5e-11 over 8 steps).
    continuation_atol = 1e-7
    observation_atol = 1e-5  # depth, metres
    hold_action = 6          # grasp: the jaws stay shut on the lifted cube
    scripted_steps = 30      # the jaws shut at step 29 (seed 2): closing on the cube

    def scripted_action(self, task):
        return grasp.scripted_action(task)

    def scripted_state_is_reached(self, task):
        return task.grip == 1

    def make_object_under_test(self, max_steps=None):
        return make_task('grasp', seed=0, max_steps=max_steps)

    def reach_termination(self, task):
        task.set_state(load_keyframes(task)[2][1])  # 'fingers around the cube'
        return grasp.solve(task, budget=60)[-1]


class TestConveyanceContract(TaskContract):
    hold_action = 7  # close: the ball lies in the basket, the gripper stays where it is
    scripted_steps = 43  # the fingers close at step 39 (seed 2): closing on the ball

    def scripted_action(self, task):
        return conveyance.scripted_action(task)

    def scripted_state_is_reached(self, task):
        return task.grip == 1

    def make_object_under_test(self, max_steps=None):
        return make_task('conveyance', seed=0, max_steps=max_steps)

    def reach_termination(self, task):
        task.reset(seed=1)
        x, y = conveyance.basket_centre(task.green)  # the ball dropped into the green basket
        task.set_state(task.state_with({}, {'ball': [x, y, 0.2, 1.0, 0.0, 0.0, 0.0]}, {}))
        for _ in range(40):
            step = task.step(7)
            if step.terminated or step.truncated:
                break
        return step


class TestPickAndPlaceContract(TaskContract):
    hold_action = 5  # magnet off: nothing held, the stack stands
    scripted_steps = 64  # the magnet takes plate 1 at step 62 (seed 2): lifting it

    def scripted_action(self, task):
        return pick_and_place.scripted_action(task)

    def scripted_state_is_reached(self, task):
        return task.held == 1

    def make_object_under_test(self, max_steps=None):
        return make_task('pick_and_place', seed=0, max_steps=max_steps)

    def reach_termination(self, task):
        half = pick_and_place.PLATE_HALF
        stack = {f'plate_{i}': [0.01 * (i == 1), 0.01 * (i == 2), (2 * i + 1) * half, 1.0, 0.0, 0.0, 0.0]
                 for i in range(3)}
        agent = {'agent_x': 0.8, 'agent_y': 0.8, 'agent_yaw': 0.0}
        task.set_state(task.state_with(agent, stack, {'target_x': 0.8, 'target_y': 0.8, 'target_yaw': 0.0,
                                                      'held': -1.0}))
        return task.step(5)


class TestMarioContract(TaskContract):
    """Super Mario Bros. 1-1 (trl_sim.mario): the start is the shipped one, every run from a snapshot repeats bit
    for bit; the scripted state is mid-air in a jump to the right."""

    randomised_reset = False
    short_max_steps = 20      # no episode from the start ends sooner (the first goomba is ~39 steps away)
    hold_action = 1           # R: on the flagpole nothing an action does ends the slide
    scripted_steps = 4       # up in the first jump

    def make_object_under_test(self, max_steps=None):
        return make_task('mario', max_steps=max_steps)

    def scripted_action(self, task):
        from trl_sim.mario_playthrough import HOP
        return HOP[task.steps % len(HOP)]

    def scripted_state_is_reached(self, task):
        return task.position()[1] < 11.0  # off the ground

    def reach_termination(self, task):
        from trl_sim.mario import shipped_goal
        from trl_sim.mario_playthrough import HOP
        task.set_state(shipped_goal(task))
        for i in range(80):
            step = task.step(HOP[i % len(HOP)])
            if step.terminated:
                return step
        raise AssertionError('hopping right from the shipped goal did not end the episode in 80 steps')
