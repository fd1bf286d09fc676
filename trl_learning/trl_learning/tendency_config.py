"""tendency_node's typed configuration (its ROS parameters, with their descriptions), checked without ROS."""
import dataclasses
from typing import List

from trl_common.task_types import LEARNER_IMAGES, TaskSpec
from trl_learning.tendency import MAX_OBSERVATIONS
from trl_learning.trl_config import HINT_MAPPINGS


@dataclasses.dataclass
class TendencyNodeConfig:
    task_spec: str = '/trl/worker0/sim_node/task_spec'
    task_spec_timeout_s: float = 30.0
    obs_shape: List[int] = dataclasses.field(default_factory=list)
    encoding: str = ''
    observation_encoding: str = ''
    hint_mapping: str = 'centered'
    epochs: int = 20
    learning_rate: float = 1e-3
    run_dir: str = ''
    seed: int = 0
    max_train_observations: int = MAX_OBSERVATIONS
    max_request_observations: int = 10000
    curriculum: str = '/trl/curriculum_node'

    DESCRIPTIONS = {
        'task_spec': "a driver's latched trl_msgs/TaskSpec topic: the observations' shape and encodings come from "
                     "it (the parameters below, when set, must agree; trl train sets it to lane 0's driver's); empty: "
                     "standalone, set them here",
        'task_spec_timeout_s': 'how long to wait for the task spec at start (> 0)',
        'obs_shape': 'shape of one observation image: [height, width] (mono8, 32FC1) or [height, width, 3] '
                     "(rgb8); []: the task spec's",
        'encoding': "image encoding of the driver's observations (a trl_common.task_types.LEARNER_IMAGES key: "
                    "rgb8, bgr8, rgba8, bgra8, mono8, 8UC1, mono16, 32FC1, 16UC1); the workers send them on as "
                    "converted (rgb8, mono8 or 32FC1); '': the task spec's",
        'observation_encoding': "what the classifier sees: maze_codes (mono8 cell codes 0..4, one-hot, as the "
                                "policy network does), mono8 (grey levels), rgb8, depth; '': the task spec's "
                                "(standalone: maze_codes for mono8)",
        'hint_mapping': "P(success) -> hint: 'centered' (2p - 1) or 'sign' (+-1)",
        'epochs': 'passes over a phase\'s data per update (>= 1)',
        'learning_rate': 'Adam step size of the classifier (> 0)',
        'run_dir': 'folder for tendency.pt (loaded at start if present, saved after every update); empty: none',
        'seed': 'seed of the classifier\'s initial weights and data order',
        'max_train_observations': 'cap on the observations of one update: a phase\'s data is held as a uniform '
                                  'random sample of at most this many, so an update takes at most epochs x this '
                                  'many sample passes (>= 1)',
        'max_request_observations': 'most observations one ~/evaluate or ~/submit request may carry (>= 1)',
        'curriculum': 'node whose ~/phase_status decides which phase\'s episodes and updates are taken; '
                      'empty: standalone, any phase after the trained one',
    }

    def validate(self) -> 'TendencyNodeConfig':
        channels = TaskSpec.CHANNELS
        if self.encoding and self.encoding not in LEARNER_IMAGES:
            raise ValueError(f'parameter encoding = {self.encoding!r}: one of {sorted(LEARNER_IMAGES)}')
        kind = LEARNER_IMAGES.get(self.encoding, '')
        if self.obs_shape and (min(self.obs_shape) < 1 or kind and (
                len(self.obs_shape) != channels[kind] or kind == 'rgb8' and self.obs_shape[2] != 3)):
            raise ValueError(f'parameter obs_shape = {list(self.obs_shape)}: {self.encoding or "the"} images need '
                             f'{"[height, width, 3]" if kind == "rgb8" else "[height, width]"}')
        if not self.task_spec:  # standalone: the observations are described here
            if not self.encoding or not self.obs_shape:
                raise ValueError('parameters obs_shape and encoding: required when task_spec is empty (standalone)')
            self.observation_encoding = self.observation_encoding or TaskSpec.LEARNER[kind][0]
            try:
                self.task().check()
            except ValueError as exc:  # the observation_encoding does not fit the images
                raise ValueError(f'parameter observation_encoding = {self.observation_encoding!r}: '
                                 f'{str(exc).split(": ", 1)[1]}') from exc
        elif not self.task_spec_timeout_s > 0:
            raise ValueError(f'parameter task_spec_timeout_s = {self.task_spec_timeout_s}: must be > 0')
        if self.hint_mapping not in HINT_MAPPINGS:
            raise ValueError(f'parameter hint_mapping = {self.hint_mapping!r}: one of {HINT_MAPPINGS}')
        if self.max_train_observations < 1 or self.max_request_observations < 1:
            raise ValueError(f'parameters max_train_observations = {self.max_train_observations} and '
                             f'max_request_observations = {self.max_request_observations}: must be >= 1')
        if self.epochs < 1 or not self.learning_rate > 0:
            raise ValueError(f'parameters epochs = {self.epochs} (>= 1) and learning_rate = {self.learning_rate} '
                             f'(> 0)')
        return self

    def task(self) -> TaskSpec:
        """The observations this node takes, as a TaskSpec (standalone: from the parameters)."""
        try:
            return TaskSpec('standalone', 1, (), tuple(self.obs_shape), self.encoding, self.observation_encoding, 1)
        except TypeError as exc:
            raise ValueError(f'parameter obs_shape = {self.obs_shape!r}: {exc}') from exc

    def serve(self, spec: TaskSpec, source: str) -> 'TendencyNodeConfig':
        """Take the observation facts of the driver's task (those set here must agree)."""
        got = spec.served({'observation_shape': self.obs_shape, 'image_encoding': self.encoding,
                           'observation_encoding': self.observation_encoding}, source,
                          names={'observation_shape': 'obs_shape', 'image_encoding': 'encoding'})
        self.obs_shape = list(got['observation_shape'])
        self.encoding, self.observation_encoding = got['image_encoding'], got['observation_encoding']
        return self

    @property
    def received_encoding(self) -> str:
        """The encoding of the images this node gets from the workers: the driver's, as converted on arrival."""
        return LEARNER_IMAGES[self.encoding]
