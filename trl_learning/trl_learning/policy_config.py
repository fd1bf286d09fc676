"""policy_node's typed configuration (its ROS parameters, with their descriptions), checked without ROS."""
import dataclasses
import math

from trl_common.driver_timeouts import DriverTimeoutParameters
from trl_learning.endpoints import HINT_SOURCES, Endpoints, check_sim_node_format
from trl_learning.trl_config import VARIANTS, TRLConfig

LEARNER_ENCODINGS = ('maze_codes', 'mono8', 'rgb8', 'depth')  # networks.encode_observation


@dataclasses.dataclass
class PolicyNodeConfig(DriverTimeoutParameters):
    mode: str = 'train'
    """'train' (A3C with the curriculum) or 'eval' (run the checkpoint in run_dir from the task start, no
    learning)."""
    variant: str = 'trl'
    """'trl' (hybrid reward with the tendency node's hints, labelled episodes submitted), 'rcg' or 'plain' (task
    reward only). Must match the curriculum node's variant."""
    num_actions: int = 0
    """Size of the driver's discrete action set; 0: the driver's task_spec's (set, it must agree with it)."""
    max_episode_steps: int = 0
    """The driver's episode step limit (d of Eq. 2 is revisit_window_fraction of it); 0: the driver's
    task_spec's max_steps (set, it must agree with it)."""
    sim_node_format: str = '/trl/worker{worker}/sim_node'
    """Service prefix of worker w's sim node or robot driver; {worker} is replaced by w. With a3c.envs_per_worker
    E > 1, lane k of worker w: {env} is k, {lane} is w * E + k; a format with neither gets /env{env} appended
    (the environments of a sim_node started with -p envs:=E)."""
    curriculum: str = '/trl/curriculum_node'
    """Service prefix of the curriculum node; empty: every episode starts at the task start."""
    tendency: str = '/trl/tendency_node'
    """Service prefix of the tendency node (used by variant trl)."""
    hint_source: str = 'weights'
    """Where the workers' tendency hints come from (variant trl): 'weights' (each worker computes them from the
    tendency node's latched ~/weights, published after every update: no call per rollout) or 'evaluate' (one
    ~/evaluate call per rollout). The hints are the same for the same weights; 'weights' may use the old ones
    for a rollout or two after an update, as ~/evaluate does until the update is in."""
    service_timeout_s: float = 30.0
    """A call to the curriculum or tendency node without an answer to any attempt after this long stops training
    with an error naming it (the peer is taken for gone). The driver's services have their own deadlines
    (reset_timeout_s, set_state_timeout_s, step_timeout_s, get_state_timeout_s)."""
    service_retry_s: float = 1.0
    """A call whose reply has not come after this long is sent again with the same request_id (the server
    answers a repeat from memory); each further wait doubles, up to service_timeout_s in all."""
    driver_failures: int = 3
    """A step the driver refuses, or does not answer within step_timeout_s, ends that episode as truncated
    (reported like any other) and training goes on; this many failed steps in a row on one driver stop the run
    with the driver's error (it is taken for down)."""
    tensorboard: bool = True
    """Write TensorBoard scalars (returns, success, task-start success, phase, hint rate, losses, env steps/s) to
    run_dir/tensorboard: `tensorboard --logdir <run>/tensorboard`."""
    max_env_steps: int = 0
    """Stop after this many env steps in all (a resumed run counts from its checkpoint); 0: until stopped."""
    checkpoint_every_steps: int = 20000
    """Save run_dir/policy.pt every this many env steps, while the workers train on (a restarted run resumes
    from it)."""
    run_dir: str = ''
    """Folder of policy.pt, metrics.csv and eval.json; empty: nothing is saved (and eval is refused)."""
    eval_file: str = 'eval.json'
    """Mode eval: the file in run_dir that gets the result (a plain *.json name). `trl eval RUN --task T`, a
    policy evaluated on another task (Mario 1-2 for one trained on 1-1), writes eval-<T>.json, so that the run's
    own eval.json stays."""
    eval_every_steps: int = 10000
    """Mode train: evaluate the policy from the task start every this many env steps (worker 0, between its
    episodes, on its own driver; sampled actions, as in training) and append a row to run_dir/task_start_eval.csv:
    the y-axis of the learning curves. 0: off."""
    eval_episodes: int = 20
    """Episodes of each evaluation from the task start: a point of the task-start curve (mode train), or the
    whole of mode eval (`trl train` and `trl eval` ask for their trl_train.eval_episodes)."""
    progress_extra: str = ''
    """An extra of the driver's states that tells how far through the task a state is (mario: x). With it, each
    task-start evaluation episode reports (its value at the episode's end - progress_from) / (progress_to -
    progress_from), clipped to [0, 1], and task_start_eval.csv their mean (mean_progress): for Mario the
    paper's completion degree (Table 2), at the episode's end (where he died, or the flagpole). Empty: off. A
    name the driver's states lack is refused at start (exit 2, naming it)."""
    progress_from: float = 0.0
    """The progress extra's value at the task start (mario: 2.5 tiles, 1-1's start)."""
    progress_to: float = 1.0
    """The progress extra's value at the goal (mario: 197.5625 tiles, 1-1's flagpole)."""
    stats_window: int = 50
    """Episodes in the success-rate window of ~/stats."""
    baseline: str = ''
    """'' (the variant's learner), or a learning-from-demonstration baseline of the paper's Fig. 6, with no
    curriculum (curriculum empty, variant plain; trl_learning.demonstrations): 'data_efficient' (each episode
    starts at a demonstration state drawn uniformly, or at the task start with probability
    demo_task_start_share; Popov et al. 2017) or 'pbrs_demo' (every episode from the task start, reward r_f +
    gamma Phi(s') - Phi(s) from the demonstration; Brys et al. 2015). Both need demonstration_dir."""
    demonstration_dir: str = ''
    """Folder of the demonstration: <k>.yaml (trl_common.state_files), trajectory k, its states in order (`trl
    train` writes it into the run folder). Each state is placed on lane 0's driver at the start; one it refuses
    stops the node (exit 2, naming the file and the state)."""
    demo_task_start_share: float = 0.1
    """data_efficient: the share of episodes that start at the task start, not on the demonstration (our
    choice; Popov et al. give none for their uniform variant)."""
    pbrs_scale: float = 1.0
    """pbrs_demo: Phi's largest value, w_d = 1 at a trajectory's last state (the task reward r_f is 1): our choice.
    Where that state is terminal (a maze's exit), Phi is 0 there and (L - 1) / L of this just before it."""
    pbrs_sigma: float = 1.0
    """pbrs_demo: width of Phi's Gaussian on the observation as the network sees it (one maze cell that differs
    adds 2 to ||x - x_d||^2); 1 is Brys et al.'s Sigma = I."""
    # Eq. 1-3's parameters, which the workers' hybrid reward uses: their defaults and meaning are TRLConfig's
    tendency_scale: float = TRLConfig.tendency_scale
    """TRLConfig.tendency_scale: lambda of Eq. 3, r(s) = lambda T(s) + r_f(s)."""
    revisit_threshold: float = TRLConfig.revisit_threshold
    """TRLConfig.revisit_threshold: rho of Eq. 2 above which a state is revisited and earns no tendency reward."""
    revisit_window_fraction: float = TRLConfig.revisit_window_fraction
    """TRLConfig.revisit_window_fraction: d of Eq. 2 as a fraction of the episode step limit."""
    kernel_sigma: float = TRLConfig.kernel_sigma
    """TRLConfig.kernel_sigma: sigma of the revisit kernel, Eq. 1."""
    kernel_delta: float = TRLConfig.kernel_delta
    """TRLConfig.kernel_delta: delta of the revisit kernel, Eq. 1."""
    revisited_tendency: str = TRLConfig.revisited_tendency
    """TRLConfig.revisited_tendency: the tendency term of a revisited state ('zero', the paper's, or 'penalty')."""

    def validate(self) -> 'PolicyNodeConfig':
        if self.mode not in ('train', 'eval'):
            raise ValueError(f"parameter mode = {self.mode!r}: 'train' or 'eval'")
        if self.variant not in VARIANTS:
            raise ValueError(f'parameter variant = {self.variant!r}: one of {VARIANTS}')
        if self.hint_source not in HINT_SOURCES:
            raise ValueError(f'parameter hint_source = {self.hint_source!r}: one of {", ".join(HINT_SOURCES)}')
        if self.eval_every_steps < 0:
            raise ValueError(f'parameter eval_every_steps = {self.eval_every_steps}: must be >= 0 (0 = off)')
        for name in ('checkpoint_every_steps', 'eval_episodes', 'stats_window'):
            if getattr(self, name) < 1:
                raise ValueError(f'parameter {name} = {getattr(self, name)}: must be >= 1')
        for name in ('num_actions', 'max_episode_steps'):
            if getattr(self, name) < 0:
                raise ValueError(f"parameter {name} = {getattr(self, name)}: must be >= 1 (or 0: the driver's "
                                 f"task_spec's)")
        if self.progress_extra and not self.progress_from != self.progress_to:
            raise ValueError(f'parameters progress_from = {self.progress_from} and progress_to = {self.progress_to}: '
                             f'must differ (the span of progress_extra {self.progress_extra!r})')
        if self.driver_failures < 1:
            raise ValueError(f'parameter driver_failures = {self.driver_failures}: must be >= 1')
        if self.max_env_steps < 0:
            raise ValueError(f'parameter max_env_steps = {self.max_env_steps}: must be >= 0 (0 = until stopped)')
        if not 0 < self.service_retry_s <= self.service_timeout_s:
            raise ValueError(f'parameters service_retry_s = {self.service_retry_s} and service_timeout_s = '
                             f'{self.service_timeout_s}: need 0 < service_retry_s <= service_timeout_s')
        self.driver_timeouts(self.service_retry_s)
        check_sim_node_format(self.sim_node_format)
        if (not self.eval_file.endswith('.json') or len(self.eval_file) < 6 or '/' in self.eval_file
                or self.eval_file.startswith('.')):
            raise ValueError(f'parameter eval_file = {self.eval_file!r}: a file name in run_dir ending .json '
                             f'(no folder)')
        if self.mode == 'eval' and not self.run_dir:
            raise ValueError('parameter run_dir: mode eval needs the run folder holding policy.pt')
        self.trl_config()  # the reward constants, checked by TRLConfig
        self._check_baseline()
        return self

    def _check_baseline(self) -> None:
        from trl_learning.demonstrations import BASELINES
        if self.baseline not in ('',) + BASELINES:
            raise ValueError(f"parameter baseline = {self.baseline!r}: '' or one of {list(BASELINES)}")
        if not self.baseline:
            if self.demonstration_dir:
                raise ValueError(f'parameter demonstration_dir = {self.demonstration_dir!r}: only the baselines '
                                 f'{list(BASELINES)} use a demonstration (parameter baseline)')
            return
        if self.mode == 'train' and (self.curriculum or self.variant != 'plain'):
            raise ValueError(f'parameter baseline = {self.baseline!r}: no curriculum (curriculum empty, variant '
                             f'plain), got curriculum {self.curriculum!r}, variant {self.variant!r}')
        if self.mode == 'train' and not self.demonstration_dir:
            raise ValueError(f'parameter demonstration_dir: baseline {self.baseline!r} needs a demonstration (a '
                             f'folder of state files, one trajectory each)')
        if not 0.0 <= self.demo_task_start_share <= 1.0:
            raise ValueError(f'parameter demo_task_start_share = {self.demo_task_start_share}: must be in [0, 1]')
        if not (self.pbrs_sigma > 0 and math.isfinite(self.pbrs_sigma)):
            raise ValueError(f'parameter pbrs_sigma = {self.pbrs_sigma}: must be > 0 (and finite)')
        if not (self.pbrs_scale >= 0 and math.isfinite(self.pbrs_scale)):
            raise ValueError(f'parameter pbrs_scale = {self.pbrs_scale}: must be >= 0 (and finite)')

    def trl_config(self) -> TRLConfig:
        try:
            return TRLConfig(variant=self.variant, tendency_scale=self.tendency_scale,
                             revisit_threshold=self.revisit_threshold,
                             revisit_window_fraction=self.revisit_window_fraction, kernel_sigma=self.kernel_sigma,
                             kernel_delta=self.kernel_delta, revisited_tendency=self.revisited_tendency).validate()
        except ValueError as exc:
            raise ValueError(str(exc).replace('TRLConfig.', 'parameter ')) from exc

    def endpoints(self, envs_per_worker: int = 1) -> Endpoints:
        uses = self.variant == 'trl'
        return Endpoints(self.sim_node_format, self.curriculum, self.tendency if uses else '',
                         submit_episodes=uses, timeout_s=self.service_timeout_s,
                         retry_after_s=self.service_retry_s, envs_per_worker=envs_per_worker,
                         driver_failures=self.driver_failures,
                         driver_timeouts=self.driver_timeouts(self.service_retry_s),
                         progress=self.progress_measure(), hint_source=self.hint_source)

    def progress_measure(self) -> tuple:
        """(extra, value at the task start, value at the goal) of progress_extra, or () when it is off."""
        return (self.progress_extra, self.progress_from, self.progress_to) if self.progress_extra else ()

    def serve(self, spec, a3c_config, source: str) -> None:
        """Take the driver's task (a TaskSpec read from `source`): the action count, step limit and observation
        encoding not set here come from it; one set here that differs is a ValueError naming the parameter."""
        got = spec.served({'num_actions': self.num_actions, 'max_steps': self.max_episode_steps,
                           'observation_encoding': a3c_config.observation_encoding}, source,
                          names={'max_steps': 'max_episode_steps', 'observation_encoding': 'a3c.observation_encoding'})
        self.num_actions, self.max_episode_steps = got['num_actions'], got['max_steps']
        a3c_config.observation_encoding = got['observation_encoding']


def check_a3c(a3c_config) -> None:
    """a3c.observation_encoding: one the networks take, or empty (the driver's task_spec's). (a3c.envs_per_worker
    >= 1 is A3CConfig's check; that the drivers of all its lanes are there is checked at start,
    trl_learning.ros.workers.check_drivers.)"""
    if a3c_config.observation_encoding not in ('', *LEARNER_ENCODINGS):
        raise ValueError(f'parameter a3c.observation_encoding = {a3c_config.observation_encoding!r}: one of '
                         f"{list(LEARNER_ENCODINGS)} (or empty: the driver's task_spec's)")
