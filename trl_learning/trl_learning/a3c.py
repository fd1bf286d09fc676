"""A3C (Mnih et al. 2016), the RL solver of every experiment in the Tendency RL paper. Pure torch/numpy.

The split follows SB3's policy / rollout / update: `ActorCritic` (networks.py) is the policy, `Worker.rollout`
collects up to t_max steps, `Worker.update` computes returns (returns.py) and the loss and applies it to the
shared model through the shared optimizer. `A3C.train` runs N workers as processes (Hogwild: each computes
gradients on a local copy and writes them into the shared model; Adam's statistics live in shared memory too).
One torch thread per worker, so workers do not serialise each other on the cores.

What comes in through interfaces, not ROS: the environment (`env_factory(worker_id)` -> an object with
`reset_to(start) -> obs` and `step(action) -> trl_sim.task_api.Step`), the reward shaper
(`shaper_factory()` -> a trl_learning.hybrid_reward.HybridReward, or None for the task reward alone), the start
states (`start_source.sample(rng) -> StartTicket`: trl_learning.start_tickets), the episode sink
(`episode_hook.on_episode(outcome, observations)`, a start_tickets.EpisodeSink, called in the worker process
when an episode ends: the engines report outcomes to the curriculum and labelled episodes to the tendency
classifier from there), and the outcome sink (`outcome_sink(EpisodeOutcome)`, called in the main process: the
run's logs and metrics).
"""
import dataclasses
import math
import multiprocessing
import queue as queue_module
import time
from typing import Any, Callable, List, Optional, Sequence, Tuple

import numpy as np
import torch
from torch import nn

from trl_common.task_types import Step
from trl_learning.a3c_loss import EntropyCoefficient, lanes_loss
from trl_learning.curiosity import icm_loss, intrinsic_rewards
from trl_learning.lane_eval import evaluate_lanes
from trl_learning import networks  # networks.sample_actions: looked up per call (tests/test_engines_agree.py)
from trl_learning.networks import ActorCritic, build_network, encode_observation, encode_observations
from trl_learning.start_tickets import TASK_START, EpisodeSink, StartTicket
from trl_learning.task_start_eval import EpisodePolicy, TaskStartCurve, evaluate_policy


@dataclasses.dataclass
class A3CConfig:
    network: str = 'maze'
    """Network preset of paper App. D: maze, mario, mujoco, pick_and_place."""
    observation_encoding: str = 'maze_codes'
    """How raw observations become network input (networks.encode_observation)."""
    workers: int = 2
    """Asynchronous workers (processes). The paper ran 8 or 12 threads on a GPU; this machine has 2 cores."""
    envs_per_worker: int = 1
    """Environments each worker acts for, with one batched forward pass per step for all of them (each with
    its own LSTM state) and one update from their rollouts. 1 is the paper's A3C."""
    t_max: int = 20
    """Steps per rollout before an update (A3C's t_max; 20 as in ikostrikov/pytorch-a3c and the LSTM agents of
    universe-starter-agent)."""
    gamma: float = 0.99
    """Discount (Mnih et al. 2016)."""
    gae_lambda: float = 1.0
    """GAE lambda; 1.0 gives A3C's plain n-step advantage (ikostrikov/pytorch-a3c's default)."""
    learning_rate: float = 1e-4
    """Adam step size (ikostrikov/pytorch-a3c: 1e-4)."""
    entropy_coef: float = 0.01
    """Entropy bonus beta (Mnih et al. 2016: 0.01); with entropy_target, its value at the start."""
    entropy_target: float = 0.0
    """Our option (0, the default: beta fixed, as A3C): the entropy bonus's coefficient adapts so that the
    policy's entropy per step stays near this many nats (SAC's automatic temperature, Haarnoja et al. 2018):
    after each update beta <- beta * exp(entropy_adapt_rate * (target - the update's mean entropy)), within
    [1e-6, 1] (a3c_loss.EntropyCoefficient; each worker its own). Why: on maze40 the fixed 0.01 kept the policy
    near uniform while it succeeded (1.2-1.3 of ln 4 = 1.386), and a stretch without reward tipped it to uniform;
    without a bonus it turned deterministic and stuck (success 0.9 to 0.2 by 0.5 M; docs/results.md, 2026-12-25)."""
    entropy_adapt_rate: float = 0.05
    """With entropy_target: the step of the coefficient's log per nat of entropy off the target, per update."""
    value_loss_coef: float = 0.5
    """Weight of the critic's squared error (ikostrikov/pytorch-a3c: 0.5)."""
    max_grad_norm: float = 50.0
    """Gradient-norm clip (ikostrikov/pytorch-a3c: 50)."""
    optimizer_lock: bool = False
    """Our option (False, the default, is Hogwild as A3C and ikostrikov/pytorch-a3c run it: the workers step the
    shared optimizer at once): True makes the workers take turns in SharedAdam.step, behind one lock. Why:
    Adam's moments are shared tensors updated in place, so two workers stepping one parameter at once can lose
    one's update of the second moment and keep its first; for a parameter that seldom has a gradient (its second
    moment near 0) the step m / (sqrt(v) + eps) is then orders of magnitude larger than Adam allows (about 3 x
    the learning rate). maze40 checkpoints held single weights of 18-353 after 15-20 k updates at a learning rate
    of 5e-4, which Adam alone moves by at most ~30 in that many; the one run with the lock held none (largest
    0.49) and its policy broke all the same (docs/results.md, 2026-12-25)."""
    normalize_advantage: bool = False
    """Our option (False, the default, is A3C's plain advantage, Mnih et al. 2016): the policy-gradient term of
    an update takes its advantages normalised over the update's steps (all its lanes' together: minus their
    mean, over their std + 1e-8; as SB3's normalize_advantage), the critic's term stays as it is. Why: in a
    stretch of failing episodes every advantage is negative, and the plain loss lowers the probability of
    every action taken, pushing a near-uniform policy to the uniform one; maze40's policy broke so, from
    success 0.9 to 0 within ~100 updates (docs/results.md, 2026-12-25). Normalised, such an update still ranks
    the actions by their advantage but has no mean to push with. An update of one step is not normalised."""
    lstm_layer_norm: bool = False
    """Our option (False, the default, is App. D's plain LSTM): the LSTM's gates and cell layer-normalised
    (networks.NormLSTMCell, Ba et al. 2016), so that no gate saturates for good. Why: in three of the four
    maze40 policies that broke (went uniform, 2026-12-24/25) 82-90 % of the LSTM's output gates were below 0.05
    on every view, the LSTM's output ~0 whatever the agent saw (docs/results.md). The steps of an update then run
    in a Python loop instead of torch's fused LSTM."""
    seed: int = 0
    """Worker w seeds torch and numpy with seed + w."""
    curiosity: bool = False
    """Add ICM's intrinsic reward to the task reward and train ICM with the policy (Pathak et al. 2017, the
    paper's Table 2 baseline; trl_learning.curiosity, with its constants below)."""
    icm_eta: float = 0.01
    """Curiosity: the intrinsic reward's scale, eta / 2 times the forward model's squared error (ICM: 0.01)."""
    icm_beta: float = 0.2
    """Curiosity: the forward loss's weight against the inverse loss (ICM: 0.2)."""
    icm_loss_scale: float = 10.0
    """Curiosity: the ICM loss's weight against the policy's (ICM: 10, i.e. the paper's lambda = 0.1)."""
    device: str = 'auto'
    """Where each worker's network acts and computes its update: 'cpu', 'cuda' (or 'cuda:N'), or 'auto' (CUDA
    when torch sees a GPU, else the CPU). The shared model and its Adam stay in CPU shared memory (Hogwild across
    processes): a worker on a GPU pulls the weights to it per update and hands its gradient back."""

    def validate(self) -> 'A3CConfig':
        checks = [
            (self.workers >= 1, 'workers', 'an integer >= 1'),
            (self.envs_per_worker >= 1, 'envs_per_worker', 'an integer >= 1'),
            (self.t_max >= 1, 't_max', 'an integer >= 1'),
            (0 <= self.gamma <= 1, 'gamma', 'in [0, 1]'),
            (0 <= self.gae_lambda <= 1, 'gae_lambda', 'in [0, 1]'),
            (self.learning_rate > 0, 'learning_rate', '> 0'),
            (self.entropy_coef >= 0, 'entropy_coef', '>= 0'),
            (self.entropy_target >= 0, 'entropy_target', '>= 0 (0: the coefficient is fixed)'),
            (self.entropy_adapt_rate > 0, 'entropy_adapt_rate', '> 0'),
            (self.value_loss_coef >= 0, 'value_loss_coef', '>= 0'),
            (self.max_grad_norm > 0, 'max_grad_norm', '> 0'),
            (self.icm_eta >= 0, 'icm_eta', '>= 0 (and finite)'),
            (0 <= self.icm_beta <= 1, 'icm_beta', 'in [0, 1]'),
            (self.icm_loss_scale >= 0, 'icm_loss_scale', '>= 0 (and finite)'),
        ]
        for ok, name, allowed in checks:
            value = getattr(self, name)
            if not ok or (isinstance(value, float) and not math.isfinite(value)):
                raise ValueError(f'A3CConfig.{name} = {value!r}: must be {allowed}')
        resolve_device(self.device)
        return self

    def curiosity_constants(self):
        from trl_learning.curiosity import CuriosityConstants
        return CuriosityConstants(self.icm_eta, self.icm_beta, self.icm_loss_scale)


def resolve_device(name: str) -> torch.device:
    """'auto' | 'cpu' | 'cuda' | 'cuda:N' -> the torch device; a GPU that is not there is a ValueError."""
    if name == 'auto':
        return torch.device('cuda' if torch.cuda.is_available() else 'cpu')
    if name == 'cpu':
        return torch.device('cpu')
    if name == 'cuda' or (name.startswith('cuda:') and name[5:].isdigit()):
        if not torch.cuda.is_available():
            raise ValueError(f'A3CConfig.device = {name!r}: torch sees no CUDA device here (use cpu or auto)')
        index = int(name[5:]) if ':' in name else 0
        if index >= torch.cuda.device_count():
            raise ValueError(f'A3CConfig.device = {name!r}: there are {torch.cuda.device_count()} CUDA devices')
        return torch.device(name)
    raise ValueError(f"A3CConfig.device = {name!r}: must be 'auto', 'cpu', 'cuda' or 'cuda:N'")


class SharedAdam(torch.optim.Adam):
    """Adam whose moment estimates and step counts are in shared memory, created eagerly so that worker
    processes share them (the pattern of ikostrikov/pytorch-a3c)."""

    def __init__(self, params, lr: float, lock=None):
        super().__init__(params, lr=lr)
        self.lock = lock  # a multiprocessing lock the workers step behind (A3CConfig.optimizer_lock), or None
        for group in self.param_groups:
            for p in group['params']:
                state = self.state[p]
                state['step'] = torch.zeros(())
                state['exp_avg'] = torch.zeros_like(p.data)
                state['exp_avg_sq'] = torch.zeros_like(p.data)
        self.share_memory()

    def share_memory(self) -> None:
        for group in self.param_groups:
            for p in group['params']:
                for value in self.state[p].values():
                    value.share_memory_()

    def step(self, closure=None):
        if self.lock is None:
            return super().step(closure)
        with self.lock:
            return super().step(closure)

    def __getstate__(self):  # the lock travels to the worker processes with the optimizer (Optimizer drops it)
        return dict(super().__getstate__(), lock=self.lock)

    def __setstate__(self, state):
        lock = state.pop('lock', None)
        super().__setstate__(state)
        self.lock = lock


@dataclasses.dataclass
class EpisodeOutcome:
    worker: int
    start_id: int
    success: bool
    steps: int
    task_return: float
    total_return: float
    global_steps: int
    wall_time: float = 0.0  # time.time() when the worker finished the episode
    hinted_steps: int = 0   # steps whose reward got a tendency hint (not revisited, variant with hints)
    phase_index: int = 0    # curriculum phase of the start state (its ticket's)
    # the loss terms per step, averaged over the updates made during the episode (for logs: TensorBoard)
    policy_loss: float = 0.0
    value_loss: float = 0.0
    entropy: float = 0.0
    entropy_coef: float = 0.0  # the entropy bonus's coefficient (A3CConfig.entropy_target adapts it)
    # ICM's inverse and forward losses per step (trl_learning.curiosity), the same means; None without ICM
    icm_inverse_loss: Optional[float] = None
    icm_forward_loss: Optional[float] = None


def update_loss(model: ActorCritic, rollouts, rewards, config: A3CConfig, terms: Optional[dict] = None,
                entropy_coef: Optional[float] = None):
    """The loss of an update: the A3C loss of the rollouts (trl_learning.a3c_loss), plus ICM's when the network
    has it (trl_learning.curiosity)."""
    loss = lanes_loss(model, rollouts, rewards, config, terms, entropy_coef)
    if getattr(model, 'icm', None) is not None:
        loss = loss + icm_loss(model.icm, rollouts, config.curiosity_constants(), terms)
    return loss


def pull(local: nn.Module, shared: nn.Module) -> None:
    """Copy the shared model's weights into a worker's network in place (load_state_dict builds a dict of every
    tensor per update; the networks have no buffers)."""
    with torch.no_grad():
        for mine, theirs in zip(local.parameters(), shared.parameters()):
            mine.copy_(theirs)


class ModelPolicy(EpisodePolicy):
    """A network acting alone (no update): its LSTM state reset at every episode, actions sampled from its
    softmax as in training. What evaluation from the task start drives."""

    def __init__(self, model: ActorCritic, observation_encoding: str):
        self.model, self.encoding = model, observation_encoding
        self.state = None

    def begin(self) -> None:
        self.device = next(self.model.parameters()).device
        self.state = tuple(s.to(self.device) for s in self.model.initial_state())

    def act(self, observation) -> int:
        x = torch.from_numpy(encode_observation(observation, self.encoding)).unsqueeze(0).to(self.device)
        with torch.no_grad():
            logits, _, self.state = self.model(x, self.state)
        return int(networks.sample_actions(logits)[0])


class TaskStartSource:
    """Every episode starts at the task start (reset())."""

    def sample(self, rng: np.random.Generator) -> StartTicket:
        return TASK_START


@dataclasses.dataclass
class FixedStartSet:
    """Start states drawn uniformly from a list (a curriculum phase); start_id = index + 1."""

    states: Sequence[Any]

    def sample(self, rng: np.random.Generator) -> StartTicket:
        i = int(rng.integers(len(self.states)))
        return StartTicket(i + 1, self.states[i])


@dataclasses.dataclass
class Rollout:
    """Up to t_max steps of one episode: enough to replay them through the network for the update."""

    inputs: List[torch.Tensor]           # encoded observations the actions were chosen from
    actions: List[int]
    initial_state: Any                   # LSTM state before the first step (detached)
    task_rewards: List[float]
    next_observations: List[np.ndarray]  # raw observations each step produced (for the reward shaper)
    terminated: bool
    truncated: bool
    bootstrap: float                     # V of the last next observation (0 when terminated)
    next_inputs: List[torch.Tensor] = dataclasses.field(default_factory=list)  # next_observations encoded
    learning: str = 'all'                # what the update takes from it (start_tickets.LEARNINGS)


class Worker:
    """One environment, one local network; `run_update()` = one rollout + one update of the shared model."""

    def __init__(self, worker_id: int, config: A3CConfig, shared_model: ActorCritic, optimizer, env,
                 shaper=None, start_source=None, episode_hook: Optional[EpisodeSink] = None):
        self.id, self.config, self.shared, self.optimizer = worker_id, config, shared_model, optimizer
        self.env, self.shaper = env, shaper
        self.start_source = start_source or TaskStartSource()
        self.hook = episode_hook
        self.episode_observations: Optional[List[np.ndarray]] = None
        self.rng = np.random.default_rng(config.seed + worker_id)
        self.entropy_coef = EntropyCoefficient(config)  # fixed, or adapted (A3CConfig.entropy_target)
        self.local = build_network(config.network, shared_model.input_shape, shared_model.num_actions,
                                   config.curiosity, config.lstm_layer_norm).to(resolve_device(config.device))
        self.lstm_state = None
        self.obs = None
        self.x = None  # self.obs encoded: each frame is encoded once, for the network and the revisit kernel
        self.start_id = self.phase_index = 0  # the episode's ticket (trl_learning.start_tickets)
        self.episode_limit = 0  # this episode's own step limit from its ticket, 0 = the env's alone
        self.learning = 'all'  # what updates take from this episode, from its ticket (start_tickets.LEARNINGS)
        self.episode_steps = 0
        self.total_steps = 0
        self.episode_task_return = self.episode_total_return = 0.0
        self.episode_hinted = 0
        self.episode_loss, self.episode_updates = {}, 0

    @property
    def device(self) -> torch.device:
        """Where this worker's network is (A3C.evaluate acts with the shared model, on the CPU)."""
        return next(self.local.parameters()).device

    def encode(self, obs) -> torch.Tensor:
        return torch.from_numpy(encode_observation(obs, self.config.observation_encoding)).unsqueeze(0)

    def begin_episode(self) -> None:
        ticket = self.start_source.sample(self.rng)
        self.start_id, self.phase_index, self.episode_limit = ticket.start_id, ticket.phase_index, ticket.max_steps
        self.learning = ticket.learning
        self.obs = self.env.reset_to(ticket.state)
        self.x = self.encode(self.obs)
        self.lstm_state = tuple(s.to(self.device) for s in self.local.initial_state())  # reset per episode
        self.episode_steps = 0
        self.episode_task_return = self.episode_total_return = 0.0
        self.episode_hinted = 0
        self.episode_loss, self.episode_updates = {}, 0
        self.episode_observations = [self.obs] if self.hook is not None and self.hook.needs_observations else None
        if self.shaper is not None:
            self.shaper.start_episode(self.obs, self.x[0].numpy() if self._kernel_shares_encoding() else None)

    def _kernel_shares_encoding(self) -> bool:
        return getattr(self.shaper, 'encoding', None) == self.config.observation_encoding

    def rollout(self) -> Rollout:
        """Act for up to t_max steps (no graph kept: the update replays the steps with gradients)."""
        if self.obs is None:
            self.begin_episode()
        # Truncated backprop through time: the LSTM state carries over, its gradient does not.
        self.lstm_state = tuple(s.detach() for s in self.lstm_state)
        r = Rollout([], [], self.lstm_state, [], [], False, False, 0.0, learning=self.learning)
        device = self.device  # looked up once per rollout, not per step
        with torch.no_grad():
            for _ in range(self.config.t_max):
                x = self.x
                logits, _, self.lstm_state = self.local(x.to(device), self.lstm_state)
                action = int(networks.sample_actions(logits)[0])
                if self.act(r, x, action):
                    break
            if not r.terminated:
                _, v, _ = self.local(self.x.to(device), self.lstm_state)
                r.bootstrap = float(v[0])
        return r

    def act(self, r: Rollout, x: torch.Tensor, action: int) -> bool:
        """Step the environment with `action` (chosen from input `x`), record the step in rollout `r` and the
        episode; True when the episode ended (then `r` says how)."""
        return self.record(r, x, action, self.env.step(action))

    def send(self, action: int) -> None:
        """The first half of a step that overlaps with other lanes' steps: an env with `step_async(action)` /
        `step_wait()` (SB3's VecEnv names; the node suite's driver client) gets its request now, and the worker
        waits for all of them afterwards (`receive`); any other env is stepped in `receive`."""
        if hasattr(self.env, 'step_async'):
            self.env.step_async(action)
        else:
            self._action = action

    def receive(self) -> Step:
        return self.env.step_wait() if hasattr(self.env, 'step_async') else self.env.step(self._action)

    def record(self, r: Rollout, x: torch.Tensor, action: int, step: Step,
               next_x: Optional[torch.Tensor] = None) -> bool:
        """Record a step the environment took in rollout `r` and the episode (`next_x`: its observation
        encoded, if the caller did it); True when the episode ended."""
        self.x = next_x if next_x is not None else self.encode(step.observation)
        r.next_inputs.append(self.x)
        r.inputs.append(x)
        r.actions.append(action)
        r.task_rewards.append(float(step.reward_terms.get('task', step.reward)))
        r.next_observations.append(step.observation)
        if self.episode_observations is not None:
            self.episode_observations.append(step.observation)
        self.obs = step.observation
        self.episode_steps += 1
        self.total_steps += 1
        if step.terminated or step.truncated:
            r.terminated, r.truncated = step.terminated, step.truncated
            return True
        if self.episode_limit and self.episode_steps >= self.episode_limit:
            r.truncated = True  # the start's own limit (a candidate being measured): a time limit, bootstrapped
            return True
        return False

    def rewards(self, r: Rollout, hints: Optional[np.ndarray] = None) -> np.ndarray:
        """The rollout's rewards, shaped if this lane has a shaper; `hints`: the tendency hints of its
        next observations, if the caller fetched them (the batched worker, one call for all lanes)."""
        task = np.array(r.task_rewards)
        curious = 0.0
        if getattr(self.local, 'icm', None) is not None:  # ICM's intrinsic reward (trl_learning.curiosity)
            curious = intrinsic_rewards(self.local.icm, [r], self.config.curiosity_constants())[0]
        if self.shaper is None:
            return task + curious
        encoded = torch.cat(r.next_inputs).numpy() if self._kernel_shares_encoding() else None
        # one hint batch per rollout
        terms = self.shaper.shape(np.stack(r.next_observations), task, encoded, hints=hints,
                                  terminated=r.terminated)
        if self.shaper.hint_fn is not None:
            self.episode_hinted += int((~terms.revisited).sum())
        return terms.total + curious

    def loss(self, r: Rollout, rewards: np.ndarray, model: Optional[ActorCritic] = None) -> torch.Tensor:
        """A3C loss: policy gradient with the n-step (or GAE) advantage, critic MSE, entropy bonus
        (trl_learning.a3c_loss, here for one lane)."""
        terms = {}
        loss = update_loss(model or self.local, [r], [rewards], self.config, terms, self.entropy_coef.value)
        self.entropy_coef.after_update(terms)
        self.note_loss(terms)
        return loss

    def note_loss(self, terms: dict) -> None:
        """Count an update's loss terms into the episode's means (EpisodeOutcome.policy_loss, ...)."""
        for name, value in terms.items():
            self.episode_loss[name] = self.episode_loss.get(name, 0.0) + value
        self.episode_updates += 1

    def apply(self, loss: torch.Tensor) -> None:
        self.local.zero_grad()
        loss.backward()
        policy = [p for name, p in self.local.named_parameters() if not name.startswith('icm.')]
        nn.utils.clip_grad_norm_(policy, self.config.max_grad_norm)
        if getattr(self.local, 'icm', None) is not None:  # ICM's gradients are clipped apart, as ICM does
            nn.utils.clip_grad_norm_(self.local.icm.parameters(), self.config.max_grad_norm)
        for local_p, shared_p in zip(self.local.parameters(), self.shared.parameters()):
            # Hogwild: hand this worker's gradient to the shared model (in CPU shared memory)
            shared_p.grad = local_p.grad if local_p.grad.device == shared_p.device else local_p.grad.to(shared_p.device)
        self.optimizer.step()

    def run_update(self) -> Optional[EpisodeOutcome]:
        """Sync from the shared model, one rollout, one update. Returns the episode's outcome if it ended."""
        pull(self.local, self.shared)
        r = self.rollout()
        rewards = self.rewards(r)
        if self.learning != 'none':
            self.apply(self.loss(r, rewards))
        return self.finish_rollout(r, rewards)

    def finish_rollout(self, r: Rollout, rewards: np.ndarray) -> Optional[EpisodeOutcome]:
        """Count the rollout into the episode; at the episode's end, its outcome (and the hook told)."""
        self.episode_task_return += float(np.sum(r.task_rewards))
        self.episode_total_return += float(np.sum(rewards))
        if r.terminated or r.truncated:
            means = {k: v / max(1, self.episode_updates) for k, v in self.episode_loss.items()}
            outcome = EpisodeOutcome(self.id, self.start_id, bool(r.terminated and self.episode_task_return > 0),
                                     self.episode_steps, self.episode_task_return, self.episode_total_return, 0,
                                     hinted_steps=self.episode_hinted, phase_index=self.phase_index, **means)
            if self.hook is not None:
                self.hook.on_episode(outcome, self.episode_observations)
            self.obs = None  # the next rollout begins a new episode (and resets the LSTM state)
            self.episode_observations = None
            return outcome
        return None


class BatchedWorker:
    """A worker that acts for E environments at once (the PAAC / GA3C way to use a batch): E lanes, each a
    Worker with its own environment, shaper, hook, LSTM state and episode, sharing one local network. A step is
    one batched forward pass for the lanes still in their rollout; a lane's rollout ends at t_max steps or at
    its episode's end (then it waits for the others); the update is one gradient of the sum of the E lanes' A3C
    losses, handed to the shared model as one Hogwild step. Workers stay asynchronous among themselves. With E
    = 1 the worker is a plain Worker (A3C.train never builds a BatchedWorker for 1)."""

    def __init__(self, lanes: List[Worker]):
        if not lanes:
            raise ValueError('BatchedWorker: no lanes')
        self.lanes, self.local = lanes, lanes[0].local
        for lane in lanes:
            lane.local = self.local  # one network acts for all of them
        self.shared, self.optimizer, self.config = lanes[0].shared, lanes[0].optimizer, lanes[0].config
        # set before a task-start evaluation (worker 0): a lane whose episode ends begins no new one, so that
        # the evaluation can take every lane once all have ended (no training episode is cut short)
        self.draining = False

    @property
    def idle(self) -> bool:
        """Every lane between episodes (what a draining worker waits for)."""
        return all(lane.obs is None for lane in self.lanes)

    @property
    def total_steps(self) -> int:
        return sum(lane.total_steps for lane in self.lanes)

    def rollouts(self) -> List[Optional[Rollout]]:
        """Each lane's rollout of up to t_max steps, acting with one forward pass per step for all lanes still
        in theirs (no graph kept, as Worker.rollout); None for a lane that is draining (between episodes while
        `draining`)."""
        lanes = self.lanes
        for lane in lanes:
            if lane.obs is None and not self.draining:
                lane.begin_episode()
        out = [None if lane.obs is None else Rollout([], [], tuple(s.detach() for s in lane.lstm_state), [], [],
                                                     False, False, 0.0, learning=lane.learning) for lane in lanes]
        active = [i for i in range(len(lanes)) if out[i] is not None]
        for i in active:
            lanes[i].lstm_state = out[i].initial_state
        with torch.no_grad():
            for _ in range(self.config.t_max):
                if not active:
                    break
                xs = [lanes[i].x for i in active]
                h = torch.cat([lanes[i].lstm_state[0] for i in active])
                c = torch.cat([lanes[i].lstm_state[1] for i in active])
                logits, _, (h, c) = self.local(torch.cat(xs).to(h.device), (h, c))
                actions = networks.sample_actions(logits).tolist()
                for k, i in enumerate(active):  # every lane's step is sent before any answer is awaited
                    lanes[i].lstm_state = (h[k:k + 1], c[k:k + 1])
                    lanes[i].send(int(actions[k]))
                steps = [lanes[i].receive() for i in active]
                # all new frames encoded in one call
                nx = torch.from_numpy(encode_observations([st.observation for st in steps],
                                                          self.config.observation_encoding))
                still = []
                for k, i in enumerate(active):
                    if not lanes[i].record(out[i], xs[k], int(actions[k]), steps[k], nx[k:k + 1]):
                        still.append(i)
                active = still
            going = [i for i in range(len(lanes)) if out[i] is not None and not out[i].terminated]
            if going:  # one batched pass for every bootstrap value V(s_T)
                h = torch.cat([lanes[i].lstm_state[0] for i in going])
                c = torch.cat([lanes[i].lstm_state[1] for i in going])
                _, v, _ = self.local(torch.cat([lanes[i].x for i in going]).to(h.device), (h, c))
                for k, i in enumerate(going):
                    out[i].bootstrap = float(v[k])
        return out

    def hints(self, rs: List[Rollout]) -> List[Optional[np.ndarray]]:
        """The tendency hints of every lane's rollout from one hint_fn call (in the node suite: one
        EvaluateTendency request for the whole batch, not E); None per lane where there are no hints."""
        shaper = self.lanes[0].shaper
        if shaper is None or getattr(shaper, 'hint_fn', None) is None:
            return [None] * len(rs)
        hints = np.asarray(shaper.hint_fn(np.concatenate([np.stack(r.next_observations) for r in rs])),
                           dtype=np.float64)
        ends = np.cumsum([len(r.next_observations) for r in rs])
        if hints.shape != (ends[-1],):
            raise ValueError(f'hybrid reward: hint_fn gave {hints.shape} hints for {ends[-1]} steps')
        return np.split(hints, ends[:-1])

    def run_update(self) -> List[EpisodeOutcome]:
        """Sync from the shared model, the lanes' rollouts, one update from the sum of their losses. Returns the
        outcomes of the episodes that ended."""
        pull(self.local, self.shared)
        got = self.rollouts()
        lanes = [lane for lane, r in zip(self.lanes, got) if r is not None]  # a draining lane sits this one out
        rs = [r for r in got if r is not None]
        if not rs:
            return []
        hints = self.hints(rs)
        rewards = [lane.rewards(r, h) for lane, r, h in zip(lanes, rs, hints)]
        learn = [k for k, r in enumerate(rs) if r.learning != 'none']  # lanes measuring only act, learn nothing
        if learn:
            terms, coef = {}, self.lanes[0].entropy_coef  # the worker's: its lanes' updates are one
            self.lanes[0].apply(update_loss(self.local, [rs[k] for k in learn], [rewards[k] for k in learn],
                                            self.config, terms, coef.value))  # one replay for all the lanes
            coef.after_update(terms)
            for k in learn:  # each lane's episode logs the batch's terms (one update for all of them)
                lanes[k].note_loss(terms)
        return [o for o in (lane.finish_rollout(r, rw) for lane, r, rw in zip(lanes, rs, rewards)) if o]


def _evaluate_if_due(worker, plan, counter, stop, evals) -> None:
    """Worker 0's task-start evaluation (trl_learning.task_start_eval): when the shared count has passed the
    mark, `episodes` episodes from the task start with the weights just pulled; the result goes to the parent,
    and the mark moves past the count. A plain worker evaluates on its environment once its episode has just
    ended. A worker with E lanes drains first (a lane whose episode ends waits; the others train on to their
    episodes' ends), then runs the episodes on all E environments side by side (trl_learning.lane_eval) and
    trains on: no training episode is cut short, and no driver serves two callers."""
    every, episodes, mark = plan
    if counter.value < mark.value:
        return
    batched = isinstance(worker, BatchedWorker)
    if batched:
        worker.draining = True
        if not worker.idle:
            return
    elif worker.obs is not None:
        return
    at = counter.value
    lanes = worker.lanes if batched else [worker]
    pull(worker.local, worker.shared)
    if batched:
        result = evaluate_lanes([lane.env for lane in lanes], worker.local, worker.config.observation_encoding,
                                episodes, should_stop=stop.is_set,
                                progress=[getattr(lane.env, 'progress', None) for lane in lanes])
        worker.draining = False
    else:
        result = evaluate_policy(worker.env, ModelPolicy(worker.local, worker.config.observation_encoding), episodes,
                                 should_stop=stop.is_set, progress=getattr(worker.env, 'progress', None))
    if result['episodes'] == episodes:  # an evaluation cut short by a stop is not a point of the curve
        evals.put((at, result))
    mark.value = (at // every + 1) * every


def _worker_main(worker_id, config, shared_model, optimizer, env_factory, shaper_factory, start_source,
                 hook_factory, counter, lock, stop_at, stop, outcomes, errors, eval_plan=None, evals=None):
    import os
    import signal
    from trl_learning.process_life import die_with_parent, watch_worker
    # the parent's pid as the parent knew it (os.getppid() is already init's if the parent died before this line)
    parent = multiprocessing.parent_process().pid if multiprocessing.parent_process() else os.getppid()
    die_with_parent(signal.SIGKILL, parent)  # the parent is gone: nobody reads what we would report
    # asked to stop but stuck (a call to a sim node that is gone): leave after 1 s, not after the call's timeout
    watch_worker(stop, parent, grace_s=1.0, avoid_files=(__file__,), what=f'a3c worker {worker_id}')
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the whole group: the parent stops us
    torch.set_num_threads(1)
    torch.manual_seed(config.seed + worker_id)
    try:
        def lane(lane_id):
            return Worker(lane_id, config, shared_model, optimizer, env_factory(lane_id),
                          shaper_factory() if shaper_factory else None, start_source,
                          hook_factory(lane_id) if hook_factory else None)
        e = config.envs_per_worker
        # E = 1: the paper's worker; E > 1: lanes worker_id * E .. worker_id * E + E - 1 (their env and rng ids)
        worker = lane(worker_id) if e == 1 else BatchedWorker([lane(worker_id * e + k) for k in range(e)])
        # a parent that died (SIGKILL) cannot set `stop`: a worker re-parented to init stops by itself
        while counter.value < stop_at and not stop.is_set() and os.getppid() == parent:
            before = worker.total_steps
            ended = worker.run_update()
            with lock:
                counter.value += worker.total_steps - before
                total = counter.value
            for outcome in (ended if isinstance(ended, list) else [ended] if ended else []):
                outcome.global_steps, outcome.wall_time = total, time.time()
                outcomes.put(outcome)
            if eval_plan is not None and worker_id == 0:
                _evaluate_if_due(worker, eval_plan, counter, stop, evals)
    except BaseException as exc:  # noqa: B902 - reported to the parent, which raises it
        import traceback
        errors.put(f'worker {worker_id}: {type(exc).__name__}: {exc}\n{traceback.format_exc()}')


class A3C:
    """The shared model and optimizer, and the worker processes that train them."""

    def __init__(self, config: A3CConfig, input_shape: Sequence[int], num_actions: int):
        self.config = config.validate()
        torch.manual_seed(config.seed)
        self.model = build_network(config.network, input_shape, num_actions, config.curiosity,
                                   config.lstm_layer_norm)
        self.model.share_memory()
        lock = multiprocessing.get_context('spawn').Lock() if config.optimizer_lock else None
        self.optimizer = SharedAdam(self.model.parameters(), lr=config.learning_rate, lock=lock)
        self.global_steps = 0
        self.episodes = 0

    def evaluate(self, env, episodes: int, should_stop: Optional[Callable[[], bool]] = None) -> dict:
        """Run the current model from the task start for `episodes` episodes on `env` (reset_to(None) / step),
        with sampled actions as in training (our choice: the paper's curves are of the stochastic policy), and
        nothing updated (trl_learning.task_start_eval.evaluate_policy). Returns episodes (run), successes,
        success_rate, mean_steps, mean_progress (NaN unless `env` measures progress: env.progress())."""
        return evaluate_policy(env, ModelPolicy(self.model, self.config.observation_encoding), episodes, should_stop,
                               progress=getattr(env, 'progress', None))

    def train(self, env_factory: Callable[[int], Any], steps: int, shaper_factory: Optional[Callable] = None,
              start_source=None, outcome_sink: Optional[Callable[[EpisodeOutcome], None]] = None,
              timeout_s: float = 3600.0, hook_factory: Optional[Callable[[int], EpisodeSink]] = None,
              should_stop: Optional[Callable[[], bool]] = None,
              curve: Optional[TaskStartCurve] = None,
              checkpoint: Optional[Tuple[int, Callable[[], None]]] = None) -> List[EpisodeOutcome]:
        """Run the workers until `steps` more env steps are done, or `should_stop()` (polled every 0.1 s) says
        so: the workers then finish their current update and exit. Factories and the start source must pickle
        (worker processes are spawned, not forked: safe with threads, rclpy and torch). `curve` (on): worker 0
        evaluates from the task start at its marks, and each result is added to it here. `checkpoint`
        (every_steps, save): save() is called here each time the count passes a multiple of every_steps, with
        global_steps and episodes up to date, while the workers train on. Why not train in chunks with a save
        between them: every chunk's end stops the workers, and an episode still running then is lost (its
        outcome never reported); maze40 with 2 x 8 lanes and chunks of 20,000 steps ran 1,250 steps per lane
        per chunk, fewer than one failing 1,600-step episode, and 80 % of its env steps were in episodes cut so.
        The weights saved are the shared model's as the workers write it (Hogwild), the state any worker pulls."""
        ctx = multiprocessing.get_context('spawn')
        counter, lock, stop = ctx.Value('q', self.global_steps), ctx.Lock(), ctx.Event()
        outcomes, errors, evals = ctx.Queue(), ctx.Queue(), ctx.Queue()
        eval_plan = None
        if curve is not None and curve.on:
            eval_plan = (curve.every_steps, curve.episodes, ctx.Value('q', curve.next_mark))
        stop_at = self.global_steps + steps
        episodes_before = self.episodes
        next_save = (self.global_steps // checkpoint[0] + 1) * checkpoint[0] if checkpoint else None
        procs = [ctx.Process(target=_worker_main, daemon=True,
                             args=(w, self.config, self.model, self.optimizer, env_factory, shaper_factory,
                                   start_source, hook_factory, counter, lock, stop_at, stop, outcomes, errors,
                                   eval_plan, evals))
                 for w in range(self.config.workers)]
        for p in procs:
            p.start()
        results = []
        deadline = time.monotonic() + timeout_s
        try:
            while any(p.is_alive() for p in procs) or not outcomes.empty():
                if should_stop is not None and not stop.is_set() and should_stop():
                    stop.set()
                if not errors.empty():
                    stop.set()  # one worker failed: stop the others rather than train on without it
                self._take_evals(evals, curve)
                if next_save is not None and counter.value >= next_save:
                    self.global_steps, self.episodes = counter.value, episodes_before + len(results)
                    checkpoint[1]()
                    next_save = (counter.value // checkpoint[0] + 1) * checkpoint[0]
                try:
                    outcome = outcomes.get(timeout=0.1)
                except queue_module.Empty:
                    if time.monotonic() > deadline:
                        raise TimeoutError(f'A3C.train: workers still running after {timeout_s} s')
                    continue
                # the steps done when the learner takes the outcome in (>= the worker's count at the episode's end,
                # by at most the other workers' current rollouts): outcomes of two workers can cross in the
                # queue, and a count taken here never runs backwards (metrics.csv, learning curves)
                outcome.global_steps = max(outcome.global_steps, counter.value)
                results.append(outcome)
                if outcome_sink:
                    outcome_sink(outcome)
        finally:
            stop.set()
            for p in procs:
                p.join(timeout=5)
                if p.is_alive():
                    p.terminate()
            self.global_steps = counter.value  # also when interrupted: a checkpoint then counts what was done
            self.episodes = episodes_before + len(results)
            self._take_evals(evals, curve)
        if not errors.empty():
            raise RuntimeError(errors.get())
        return results

    @staticmethod
    def _take_evals(evals, curve: Optional[TaskStartCurve]) -> None:
        while curve is not None:
            try:
                at, result = evals.get_nowait()
            except queue_module.Empty:
                return
            curve.add(at, result)
