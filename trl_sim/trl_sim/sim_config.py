"""sim_node's typed configuration (its ROS parameters, with their descriptions), checked without ROS."""
import dataclasses


@dataclasses.dataclass
class SimNodeConfig:
    task: str = 'maze40'
    seed: int = -1
    max_steps: int = 0
    mode: str = 'lockstep'
    rate_hz: float = 20.0
    frame_id: str = 'camera'
    envs: int = 1

    DESCRIPTIONS = {
        'task': 'task name: maze7, maze40, maze100, mazeN, grasp, conveyance, pick_and_place',
        'seed': 'layout seed for generated mazes and the reset RNG; -1 = the task default',
        'max_steps': 'steps before an episode is truncated; 0 = the task default',
        'mode': "'lockstep' (the step service drives the task) or 'free_run' (step at rate_hz from ~/action)",
        'rate_hz': 'control rate of free-run mode, Hz (> 0)',
        'frame_id': 'frame_id of the camera images',
        'envs': ('environments this node hosts (>= 1): 1 serves ~/reset, ~/step, ~/set_state, ~/get_state; E > 1 '
                 'serves E independent ones of the same task under ~/env0/ .. ~/env<E-1>/ (each its own services, '
                 'topics and task_spec; reset seed = seed + k)'),
    }

    def validate(self) -> 'SimNodeConfig':
        if self.mode not in ('lockstep', 'free_run'):
            raise ValueError(f"parameter mode = {self.mode!r}: must be 'lockstep' or 'free_run'")
        if not self.rate_hz > 0:
            raise ValueError(f'parameter rate_hz = {self.rate_hz}: must be > 0')
        if self.envs < 1:
            raise ValueError(f'parameter envs = {self.envs}: must be >= 1')
        if self.max_steps < 0:
            raise ValueError(f'parameter max_steps = {self.max_steps}: must be >= 0')
        return self
