"""tendency_node: serves tendency hints and trains the tendency classifier (paper Sec. 4.1) over ROS 2.

    ros2 run trl_learning tendency_node --ros-args -p obs_shape:="[9, 9]" -p run_dir:=runs/maze40

Services (bad input gets success = false and a message; nothing is stored or changed then):
  ~/evaluate  trl_msgs/srv/EvaluateTendency  a batch of observations -> P(success) and hints (one call a rollout)
  ~/submit    trl_msgs/srv/SubmitEpisodes    labelled episodes of the current phase, held until ~/train
  ~/train     trl_msgs/srv/TrainTendency     update from the previous weights on the held data, then drop it,
                                             then save the model (atomically) to <run_dir>/tendency.pt
Phases: episodes of a phase already trained are stale and refused (workers finish episodes after the curriculum
moved on); ~/train of phase i trains whatever is held of phases <= i and marks i trained, also when nothing was
held (then success = false, "nothing to train on"), so later stragglers of phase i cannot block phase i + 1.
At start the model is loaded from <run_dir>/tendency.pt when there is one. The node only translates messages;
the classifier is trl_learning.tendency.TendencyClassifier.
"""
import dataclasses
import pathlib
import sys
from typing import List

import numpy as np
import torch
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from trl_msgs.srv import EvaluateTendency, SubmitEpisodes, TrainTendency

from trl_learning.checkpoint import atomic_torch_save
from trl_learning.networks import MAZE_CODES, encode_observation
from trl_learning.tendency import TendencyClassifier
from trl_learning.trl_config import HINT_MAPPINGS
from trl_sim.node_runtime import guarded, run_node
from trl_sim.ros_convert import image_from_msg


@dataclasses.dataclass
class TendencyNodeConfig:
    obs_shape: List[int] = dataclasses.field(default_factory=lambda: [9, 9])
    encoding: str = 'mono8'
    maze_codes: bool = True
    hint_mapping: str = 'centered'
    epochs: int = 20
    learning_rate: float = 1e-3
    run_dir: str = ''
    seed: int = 0

    DESCRIPTIONS = {
        'obs_shape': 'shape of one observation image: [height, width] (mono8, 32FC1) or [height, width, 3] (rgb8)',
        'encoding': 'image encoding the observations must have: mono8, rgb8 or 32FC1',
        'maze_codes': 'mono8 images are Maze cell codes (0..4): one-hot them, as the policy network does; '
                      'false: treat mono8 as grey levels',
        'hint_mapping': "P(success) -> hint: 'centered' (2p - 1) or 'sign' (+-1)",
        'epochs': 'passes over a phase\'s data per update (>= 1)',
        'learning_rate': 'Adam step size of the classifier (> 0)',
        'run_dir': 'folder for tendency.pt (loaded at start if present, saved after every update); empty: none',
        'seed': 'seed of the classifier\'s initial weights and data order',
    }

    def validate(self) -> 'TendencyNodeConfig':
        channels = {'mono8': 2, '32FC1': 2, 'rgb8': 3}
        if self.encoding not in channels:
            raise ValueError(f'parameter encoding = {self.encoding!r}: one of {sorted(channels)}')
        if len(self.obs_shape) != channels[self.encoding] or min(self.obs_shape) < 1 or (
                self.encoding == 'rgb8' and self.obs_shape[2] != 3):
            raise ValueError(f'parameter obs_shape = {list(self.obs_shape)}: {self.encoding} images need '
                             f'{"[height, width, 3]" if self.encoding == "rgb8" else "[height, width]"}')
        if self.hint_mapping not in HINT_MAPPINGS:
            raise ValueError(f'parameter hint_mapping = {self.hint_mapping!r}: one of {HINT_MAPPINGS}')
        if self.epochs < 1 or not self.learning_rate > 0:
            raise ValueError(f'parameters epochs = {self.epochs} (>= 1) and learning_rate = {self.learning_rate} '
                             f'(> 0)')
        return self


class TendencyNode(Node):
    def __init__(self):
        super().__init__('tendency_node')
        defaults, values = TendencyNodeConfig(), {}
        for field in dataclasses.fields(TendencyNodeConfig):
            desc = ParameterDescriptor(description=TendencyNodeConfig.DESCRIPTIONS[field.name])
            values[field.name] = self.declare_parameter(field.name, getattr(defaults, field.name), desc).value
        values['obs_shape'] = [int(v) for v in values['obs_shape']]
        self.config = cfg = TendencyNodeConfig(**values).validate()
        shape = tuple(cfg.obs_shape)
        # what the classifier sees: (H, W, 3) -> (3, H, W); Maze codes -> 5 one-hot channels (scaled by 1/255 as
        # grey levels, codes 0..4 would be near-zero inputs that a few updates cannot separate)
        self.one_hot = cfg.encoding == 'mono8' and cfg.maze_codes
        if self.one_hot:
            self.net_shape = (MAZE_CODES,) + shape
        else:
            self.net_shape = (shape[2], shape[0], shape[1]) if len(shape) == 3 else shape
        self.classifier = TendencyClassifier(self.net_shape, cfg.hint_mapping, cfg.learning_rate, cfg.epochs,
                                             seed=cfg.seed)
        self.model_path = pathlib.Path(cfg.run_dir) / 'tendency.pt' if cfg.run_dir else None
        self.held_phase, self.trained_phase = None, 0
        if self.model_path is not None and self.model_path.is_file():
            try:
                payload = torch.load(self.model_path, weights_only=True)
                self.classifier.load_state_dict(payload)
                self.trained_phase = int(payload.get('trained_phase', 0))
            except Exception as exc:
                raise ValueError(f'{self.model_path}: cannot load the tendency model: {exc}') from exc
            self.get_logger().info(f'loaded {self.model_path} ({self.classifier.updates} updates, trained through '
                                   f'phase {self.trained_phase})')
        self.create_service(EvaluateTendency, '~/evaluate', guarded(self.get_logger(), self._evaluate))
        self.create_service(SubmitEpisodes, '~/submit', guarded(self.get_logger(), self._submit))
        self.create_service(TrainTendency, '~/train', guarded(self.get_logger(), self._train))

    def _batch(self, observations) -> np.ndarray:
        """Observation messages -> one checked array in the classifier's layout."""
        images = []
        for i, obs in enumerate(observations):
            if obs.image.encoding != self.config.encoding:
                raise ValueError(f'observation {i}: encoding {obs.image.encoding!r}, this node takes '
                                 f'{self.config.encoding!r}')
            try:
                img = image_from_msg(obs.image)
            except ValueError as exc:
                raise ValueError(f'observation {i}: {exc}') from exc
            if list(img.shape) != list(self.config.obs_shape):
                raise ValueError(f'observation {i}: image of shape {tuple(img.shape)}, this node takes '
                                 f'{tuple(self.config.obs_shape)}')
            if self.one_hot:
                img = encode_observation(img, 'maze_codes')
            elif img.ndim == 3:
                img = img.transpose(2, 0, 1)
            images.append(img)
        if not images:
            raise ValueError('no observations in the request')
        return self.classifier.check_batch(np.stack(images))

    def _evaluate(self, request, response):
        batch = self._batch(request.observations)
        probs = self.classifier.probabilities(batch)
        response.probabilities = [float(p) for p in probs]
        response.hints = [float(h) for h in self.classifier.hints(batch)]
        response.success = True
        return response

    def _submit(self, request, response):
        if not request.episodes:
            raise ValueError('no episodes in the request')
        phases = {int(e.phase_index) for e in request.episodes}
        if min(phases) <= self.trained_phase:
            raise ValueError(f'stale: episodes of phase {min(phases)}, the classifier was already trained on phase '
                             f'{self.trained_phase}')
        if len(phases) != 1 or (self.held_phase is not None and phases != {self.held_phase}):
            raise ValueError(f'episodes of phase(s) {sorted(phases)}; the held data is of phase {self.held_phase}: '
                             f'train it first (one phase at a time)')
        batches = [self._batch(e.observations) for e in request.episodes]  # all checked before any is stored
        for episode, batch in zip(request.episodes, batches):
            self.classifier.add_episode(batch, bool(episode.success))
        self.held_phase = phases.pop()
        response.stored_observations = self.classifier.held_observations
        response.success = True
        return response

    def _train(self, request, response):
        phase = int(request.phase_index)
        if phase < 1:
            raise ValueError(f'phase_index {phase}: phases are 1-based')
        if self.held_phase is not None and phase < self.held_phase:
            raise ValueError(f'phase_index {phase}: the held data is of the later phase {self.held_phase}')
        if phase < self.trained_phase:
            raise ValueError(f'phase_index {phase}: stale, phase {self.trained_phase} was trained already')
        self.trained_phase = phase  # from now on, episodes of phases <= phase are stale
        if self.held_phase is None:
            self._save()
            raise ValueError(f'nothing to train on for phase {phase}: no episodes were submitted')
        report = self.classifier.update()  # the phase's data is dropped inside
        self.held_phase = None
        self._save()
        response.loss, response.accuracy, response.samples = report.loss, report.accuracy, report.samples
        response.success = True
        return response


    def _save(self):
        if self.model_path is not None:
            payload = dict(self.classifier.state_dict(), trained_phase=self.trained_phase)
            atomic_torch_save(payload, self.model_path)


def main(args=None):
    usage = ('usage: tendency_node [--ros-args -p obs_shape:="[9, 9]" -p encoding:=mono8 -p run_dir:=DIR ...]\n'
             + __doc__.split('\n\n')[1])
    return run_node('tendency_node', TendencyNode, usage, args)


if __name__ == '__main__':
    sys.exit(main())
