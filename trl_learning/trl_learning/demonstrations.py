"""Learning from demonstration: the two baselines of the paper's Fig. 6 (Sec. 5.3), on the A3C learner.

A demonstration is one or more trajectories, each a list of task states in the order the demonstrator passed
through them (a state file per trajectory: trl_common.state_files; a scripted solver's path, or states saved
from a driver while a person teleoperated it).

- **data-efficient RL** (Popov et al. 2017, "Data-efficient deep RL for dexterous manipulation"): each episode
  starts at a state drawn uniformly from the demonstration's states, or, with probability `task_start_share`,
  at the task start; the reward is the task's alone (`DemonstrationStarts`). A trajectory's last state is not a
  start (our choice): it is where the demonstrator finished, the goal, and an episode from there is won at its
  first step (a maze's exit: any move, even into a wall, ends it with r_f = 1).
- **PBRS from demonstration** (Brys et al. 2015, "Reinforcement learning from demonstration through shaping"):
  every episode starts at the task start and the reward is r' = r_f + gamma Phi(s') - Phi(s) with

      Phi(s) = scale * max_d w_d exp(-||x(s) - x(d)||^2 / (2 sigma^2))

  over the demonstration's states d, where x is the observation as the network sees it, normalised as the
  revisit kernel's (trl_learning.kernel.normalise; a maze view one-hot, so ||.||^2 counts the cells that
  differ, twice), and w_d = (t + 1) / L for the t-th of a trajectory's L states: how far along it d is (the
  issue's form; Brys et al. weight every demonstrated pair alike, and their Phi is of state-action pairs, with
  the demonstrated action; ours is of states, so no look-ahead advice is needed). sigma = 1 is Brys et al.'s
  Sigma = I. Phi of a terminal state is 0, the convention that keeps shaping potential-based in an episodic
  task (the sum of F over an episode is then -Phi(s_0) plus discounted terms that cancel: `PotentialShaping`).
  The potential reads observations, not the driver's state, as the tendency hint does: the learner sees only
  what the driver publishes, and a demonstration's observations are the driver's answers to set_state on its
  states (policy_node does that at its start, and refuses a state the driver refuses, naming it).

Neither baseline uses the curriculum or the tendency node: no hints, no phases (trl_tools.launch_plan starts
neither node for them; PotentialShaping asks for no hints).
"""
import dataclasses
import pathlib
from typing import Callable, List, Optional, Sequence

import numpy as np

from trl_learning.kernel import normalise
from trl_learning.start_tickets import TASK_START, StartTicket

BASELINES = ('data_efficient', 'pbrs_demo')


def progress_weights(lengths: Sequence[int]) -> np.ndarray:
    """w_d = (t + 1) / L for the t-th state of each trajectory of L states, trajectories one after another."""
    if not lengths or any(int(n) < 1 for n in lengths):
        raise ValueError(f'demonstration: every trajectory needs at least one state (lengths {list(lengths)})')
    return np.concatenate([(np.arange(n) + 1.0) / n for n in lengths])


@dataclasses.dataclass
class DemonstrationStarts:
    """Popov et al.'s start distribution: the task start with probability `task_start_share`, else one of
    `states` (all trajectories' states pooled), uniformly. A start source of trl_learning.a3c: start_id 0 is
    the task start, i + 1 the demonstration's i-th state."""

    states: Sequence[object]
    task_start_share: float = 0.1

    def __post_init__(self):
        if not self.states:
            raise ValueError('data-efficient RL: the demonstration holds no states')
        if not 0.0 <= self.task_start_share <= 1.0:
            raise ValueError(f'task_start_share = {self.task_start_share}: must be in [0, 1]')

    def sample(self, rng: np.random.Generator) -> StartTicket:
        if rng.random() < self.task_start_share:
            return TASK_START
        i = int(rng.integers(len(self.states)))
        return StartTicket(i + 1, self.states[i])


class DemonstrationPotential:
    """Phi over observations (see the module's docstring): `vectors` are the demonstration's observations,
    normalised (one row per state), `weights` their w_d."""

    def __init__(self, vectors: np.ndarray, weights: np.ndarray, sigma: float = 1.0, scale: float = 1.0):
        vectors, weights = np.atleast_2d(np.asarray(vectors, dtype=np.float64)), np.asarray(weights, np.float64)
        if len(vectors) != len(weights) or not len(vectors):
            raise ValueError(f'demonstration potential: {len(vectors)} states, {len(weights)} weights')
        if not sigma > 0 or not np.isfinite(sigma):
            raise ValueError(f'pbrs_sigma = {sigma}: must be > 0')
        if not np.isfinite(scale) or scale < 0:
            raise ValueError(f'pbrs_scale = {scale}: must be >= 0')
        self.vectors, self.weights, self.sigma, self.scale = vectors, weights, float(sigma), float(scale)
        self._norms = (vectors ** 2).sum(axis=1)

    @classmethod
    def from_observations(cls, trajectories: Sequence[Sequence[np.ndarray]], sigma: float = 1.0,
                          scale: float = 1.0) -> 'DemonstrationPotential':
        """From each trajectory's observations (encoded as the network sees them), in order."""
        lengths = [len(t) for t in trajectories]
        weights = progress_weights(lengths)
        return cls(np.stack([normalise(o) for t in trajectories for o in t]), weights, sigma, scale)

    def __call__(self, frames) -> np.ndarray:
        """Phi of each frame (a batch of encoded observations, or normalised vectors)."""
        xs = np.stack([normalise(f) for f in frames])
        if xs.shape[1] != self.vectors.shape[1]:
            raise ValueError(f'demonstration potential: observations of {xs.shape[1]} values, the '
                             f'demonstration\'s of {self.vectors.shape[1]}')
        # ||x - y||^2 = ||x||^2 + ||y||^2 - 2 x.y: no (frames x states x values) array (a 64 x 64 image and a
        # demonstration of 500 states would make it a gigabyte per rollout)
        sq = (xs ** 2).sum(axis=1)[:, None] + self._norms[None, :] - 2.0 * xs @ self.vectors.T
        sq = np.maximum(sq, 0.0)  # rounding: an identical frame gives 0, not -1e-13
        return self.scale * (self.weights[None, :] * np.exp(-sq / (2.0 * self.sigma ** 2))).max(axis=1)


@dataclasses.dataclass
class ShapedTerms:
    """A rollout's reward terms: the task's and the shaping F (the worker adds them)."""

    task: np.ndarray
    shaping: np.ndarray

    @property
    def total(self) -> np.ndarray:
        return self.task + self.shaping

    @property
    def revisited(self) -> np.ndarray:  # the hybrid reward's field; no state is judged a revisit here
        return np.zeros(len(self.task), dtype=bool)


class PotentialShaping:
    """The reward shaper of PBRS (one per environment, like trl_learning.hybrid_reward.HybridReward):
    F_t = gamma Phi(s_{t+1}) - Phi(s_t), with Phi(s_{t+1}) = 0 when the episode terminated there. It keeps
    Phi of the last state it saw, so rollouts of one episode chain. `encoding`: how observations are encoded
    for Phi (networks.encode_observation), the network's."""

    hint_fn = None  # no tendency hints: the worker asks for none

    def __init__(self, potential: DemonstrationPotential, gamma: float, encoding: Optional[str] = None):
        if not 0.0 <= gamma <= 1.0:
            raise ValueError(f'PBRS: gamma = {gamma}: must be in [0, 1]')
        self.potential, self.gamma, self.encoding = potential, float(gamma), encoding
        self.last_phi: Optional[float] = None

    def _encode(self, obs):
        if self.encoding is None:
            return obs
        from trl_learning.networks import encode_observation
        return encode_observation(obs, self.encoding)

    def start_episode(self, first_observation=None, kernel_input=None) -> None:
        frame = kernel_input if kernel_input is not None else self._encode(first_observation)
        self.last_phi = float(self.potential([frame])[0])

    def shape(self, next_observations, task_rewards, kernel_inputs=None, hints=None,
              terminated: bool = False) -> ShapedTerms:
        """`terminated`: the segment's last state is terminal (Phi 0 there). `hints` are refused: PBRS uses
        none."""
        if hints is not None:
            raise ValueError('PBRS: no tendency hints (a shaper without hint_fn was given some)')
        if self.last_phi is None:
            raise RuntimeError('PBRS: start_episode first')
        task = np.asarray(task_rewards, dtype=np.float64)
        frames = kernel_inputs if kernel_inputs is not None else [self._encode(o) for o in next_observations]
        if len(frames) != len(task):
            raise ValueError(f'PBRS: {len(frames)} observations for {len(task)} task rewards')
        if not len(task):
            return ShapedTerms(task, np.zeros(0))
        phi = self.potential(frames)
        if terminated:
            phi[-1] = 0.0
        before = np.concatenate([[self.last_phi], phi[:-1]])
        self.last_phi = float(phi[-1])
        return ShapedTerms(task, self.gamma * phi - before)


@dataclasses.dataclass
class PotentialShaperFactory:
    """shaper_factory of A3C.train for pbrs_demo (picklable: the demonstration's encoded observations travel
    to the worker processes): a PotentialShaping per lane."""

    trajectories: List[List[np.ndarray]]  # each trajectory's observations, encoded as the network sees them
    gamma: float
    encoding: Optional[str]
    sigma: float = 1.0
    scale: float = 1.0

    def __post_init__(self):
        self.potential = DemonstrationPotential.from_observations(self.trajectories, self.sigma, self.scale)

    def __call__(self) -> PotentialShaping:
        return PotentialShaping(self.potential, self.gamma, self.encoding)


def demonstration_files(folder) -> List[pathlib.Path]:
    """<k>.yaml in `folder`, in the order of k (0, 1, ..., 10, ...); ValueError when there is none."""
    folder = pathlib.Path(folder)
    files = sorted((p for p in folder.glob('*.yaml') if p.stem.isdigit()), key=lambda p: int(p.stem))
    if not files:
        raise ValueError(f'{folder}: no demonstration (no trajectory files 0.yaml, 1.yaml, ...)')
    return files


def load_demonstration(folder, template, place: Callable[[object], np.ndarray]):
    """Every trajectory of the demonstration in `folder` (demonstration_files), its states read against
    `template` (the driver's state) and each placed with `place(state) -> observation` (the driver's set_state),
    which raises ValueError for a state the driver refuses. Returns (trajectories of TaskStates, the
    observations placing them gave, in the same shape). ValueError naming the file and the state."""
    from trl_common.state_files import load_states
    states, observations = [], []
    for path in demonstration_files(folder):
        named = load_states(path, template, 'demonstration state')
        if not named:
            raise ValueError(f'{path}: a trajectory with no states')
        observations.append([])
        for i, (name, state) in enumerate(named):
            try:
                observations[-1].append(place(state))
            except ValueError as exc:
                raise ValueError(f'{path}: demonstration state {i} ({name}): {exc}') from exc
        states.append([s for _, s in named])
    return states, observations


def baseline_parts(baseline: str, states, observations, encoding: str, gamma: float, task_start_share: float = 0.1,
                   sigma: float = 1.0, scale: float = 1.0) -> dict:
    """What a baseline changes of A3C.train's keyword arguments: data_efficient its start source (the
    trajectories' states pooled, each one's last left out), pbrs_demo its shaper factory (the observations
    encoded with `encoding`, the network's)."""
    if baseline == 'data_efficient':  # every state but each trajectory's last (the goal it reached)
        starts = [s for t in states for s in t[:-1]]
        if not starts:
            raise ValueError('data-efficient RL: every trajectory of the demonstration is a single state (its '
                             'goal); a start needs the states before it')
        return dict(start_source=DemonstrationStarts(starts, task_start_share))
    if baseline == 'pbrs_demo':
        from trl_learning.networks import encode_observation
        encoded = [[encode_observation(o, encoding) for o in t] for t in observations]
        return dict(shaper_factory=PotentialShaperFactory(encoded, gamma, encoding, sigma, scale))
    raise ValueError(f"baseline {baseline!r}: one of {list(BASELINES)}")
