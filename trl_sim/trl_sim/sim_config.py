"""sim_node's typed configuration (its ROS parameters, with their descriptions), checked without ROS."""
import dataclasses

IMAGE_QOS = ('sensor_data', 'reliable')


@dataclasses.dataclass
class SimNodeConfig:
    task: str = 'maze40'
    seed: int = -1
    max_steps: int = 0
    mode: str = 'lockstep'
    rate_hz: float = 20.0
    frame_id: str = ''
    envs: int = 1
    clock: bool = True
    tf: bool = True
    image_qos: str = 'sensor_data'

    DESCRIPTIONS = {
        'task': 'task name: maze7, maze40, maze100, mazeN, grasp, conveyance, pick_and_place, mario, marioW-S',
        'seed': 'layout seed for generated mazes and the reset RNG; -1 = the task default',
        'max_steps': 'steps before an episode is truncated; 0 = the task default',
        'mode': "'lockstep' (the step service drives the task) or 'free_run' (step at rate_hz from ~/action)",
        'rate_hz': 'control rate of free-run mode, Hz (> 0)',
        'frame_id': ("frame_id of the images and camera_info; '' = the task's: camera_optical_frame (MuJoCo "
                     "tasks, REP 103 optical convention, on /tf) or camera (mazes, mario)"),
        'envs': ('environments this node hosts (>= 1): 1 serves ~/reset, ~/step, ~/set_state, ~/get_state; E > 1 '
                 'serves E independent ones of the same task under ~/env0/ .. ~/env<E-1>/ (each its own services, '
                 'topics and task_spec; reset seed = seed + k)'),
        'clock': ('lockstep mode: publish /clock (rosgraph_msgs/Clock), starting at 0 and advancing by the task\'s '
                  'control period per step of environment 0, so use_sim_time nodes and bags get sim time; one '
                  'node per ROS graph should (trl train: worker 0\'s sim node)'),
        'tf': ('publish /tf and /tf_static of environment 0 (MuJoCo tasks: world -> base_link -> end_effector, '
               'base_link -> camera_link -> camera_optical_frame); mazes and mario have no frames'),
        'image_qos': ("QoS offered on image_raw and camera_info: 'sensor_data' (best effort, keep last 5, as camera "
                      "drivers offer) or 'reliable' (reliable, keep last 10)"),
    }

    def validate(self) -> 'SimNodeConfig':
        if self.mode not in ('lockstep', 'free_run'):
            raise ValueError(f"parameter mode = {self.mode!r}: must be 'lockstep' or 'free_run'")
        if not self.rate_hz > 0:
            raise ValueError(f'parameter rate_hz = {self.rate_hz}: must be > 0')
        if self.envs < 1:
            raise ValueError(f'parameter envs = {self.envs}: must be >= 1')
        if self.image_qos not in IMAGE_QOS:
            raise ValueError(f'parameter image_qos = {self.image_qos!r}: one of {list(IMAGE_QOS)}')
        if self.max_steps < 0:
            raise ValueError(f'parameter max_steps = {self.max_steps}: must be >= 0')
        return self

    def check_sim_time(self, use_sim_time: bool) -> None:
        """rclpy's own parameter use_sim_time, against the mode (ValueError explaining the refusal)."""
        if use_sim_time and self.mode == 'free_run':
            raise ValueError('parameter use_sim_time = true with mode free_run: a free-running sim_node steps on '
                             'its wall-clock timer (rate_hz) and publishes no /clock, so there is no sim time to '
                             'follow; use mode lockstep (it publishes /clock) or leave use_sim_time false')
