"""Goal states s^g (paper Assumption 2: "we know a state in which the task is accomplished") of the trl_sim tasks.

Maze: the agent on the exit cell. MuJoCo tasks: the state in which the task's scripted solver reaches the goal
from the seeded task start, so the goal is physically consistent (the cube really in the closed gripper, the
ball really in the green basket, the plates really stacked). A robot driver's user records one instead.
"""
from trl_sim.maze import Maze
from trl_sim.task_api import TaskState, run_policy


def goal_state(task) -> TaskState:
    """The goal of any registered task (its registry entry says which function below gives it)."""
    from trl_sim.tasks import goal_of
    return goal_of(task)


def maze_goal(task: Maze) -> TaskState:
    """The agent on the exit cell."""
    return task.cell_state(*task.exit)


def scripted_goal(task, seed: int = 0, budget: int = 2000) -> TaskState:
    """Where the task module's scripted_action takes the task from its start reset with `seed`, in `budget`
    steps (ValueError when it does not get there)."""
    import importlib
    module = importlib.import_module(f'trl_sim.{task.scene}')
    task.reset(seed)
    steps = run_policy(task, module.scripted_action, budget)
    if not steps or not steps[-1].terminated or steps[-1].reward_terms.get('task', 0.0) <= 0:
        raise ValueError(f'{task.name}: the scripted solver did not reach the goal in {budget} steps')
    return task.get_state()
