"""`trl train --engine embedded` and `trl eval --engine embedded`: the node suite's run in one process tree, at
in-process speed, with no DDS and no rclpy.

What runs where, against the suite:
- the A3C workers are processes, as the policy node's are; each steps its lanes' trl_sim tasks in its own process
  (`LocalEnv`, the task behind the driver calls sim_node serves: reset, set_state, step), takes its start tickets
  and reports its episodes over a pipe (trl_learning.local_links), and computes tendency hints itself from the
  classifier's weights in shared memory;
- this process holds what the curriculum and tendency nodes hold: the curriculum's loop (curriculum_run, on a task
  of its own, as the curriculum node walks on its own sim node), its CurriculumService, the TendencyService with
  its classifier (updated in the loop's thread after each phase), and the policy's PolicyRun.
The cores are the nodes' own, configured from the same params.yaml sections (trl_common.typed_params reads them as
the nodes' declare_config does), so the run folder, its files, checkpoints, progress line, exit codes and
`--resume` are the suite's, and a run folder made under one engine resumes under the other.

Simulated tasks only: a robot driver is a ROS node, which only the suite talks to.
"""
import dataclasses
import logging
import multiprocessing
import pathlib
import signal
import sys
import threading
import time
import traceback
from typing import Optional

from trl_common.typed_params import from_params, refuse_unknown
from trl_tools import launch_plan, run_end

ENGINES = ('suite', 'embedded')
"""How `trl train`, `trl eval` and `trl experiment` run a run: 'suite' (the ROS 2 nodes, the product; robots
too) or 'embedded' (the same cores in one process tree, simulated tasks only)."""


def check_engine(engine: str, external: bool = False, record: bool = False) -> None:
    """ValueError in one line for an engine that is not one of ENGINES, or the embedded engine asked for what only
    the suite does (external drivers, a bag of the run's topics)."""
    if engine not in ENGINES:
        raise ValueError(f'--engine {engine}: one of {", ".join(ENGINES)}')
    if engine != 'embedded':
        return
    if external:
        raise ValueError('--engine embedded --drivers external: the embedded engine runs simulated tasks only; '
                         'robot drivers need the node suite (--engine suite)')
    if record:
        raise ValueError('--engine embedded --record: the embedded engine publishes no topics to record; record '
                         'a run of the node suite (--engine suite)')


# ---------------------------------------------------------------------------------------------- configs
@dataclasses.dataclass
class EngineConfigs:
    """Every node's typed config, read from a session's params.yaml sections as the nodes read them."""

    sim: object
    policy: object
    a3c: object
    curriculum: Optional[object] = None
    trl: Optional[object] = None
    tendency: Optional[object] = None


def _fields(cls):
    return [f.name for f in dataclasses.fields(cls)]


def read_configs(session: launch_plan.RunSpec, spec, variant: str) -> EngineConfigs:
    """The configs of the nodes a run of `variant` starts, from `session` (run-folder paths absolute); each filled
    from the task's spec where the node would take it from its driver's task_spec, and refused, naming the key and
    the nearest parameter, for a key no node parameter is."""
    from trl_learning.a3c import A3CConfig
    from trl_learning.curriculum_config import REWARD_PARAMETERS, CurriculumNodeConfig
    from trl_learning.policy_config import PolicyNodeConfig, check_a3c
    from trl_learning.tendency_config import TendencyNodeConfig
    from trl_learning.trl_config import TRLConfig
    from trl_sim.sim_config import SimNodeConfig
    sim_params = session.params('sim_node')
    refuse_unknown(sim_params, _fields(SimNodeConfig), '/**/sim_node')
    sim = from_params(SimNodeConfig, sim_params)
    policy_params = dict(session.params('policy_node'))
    a3c_params = policy_params.pop('a3c', None) or {}
    refuse_unknown(policy_params, _fields(PolicyNodeConfig), '/**/policy_node')
    refuse_unknown(a3c_params, _fields(A3CConfig), '/**/policy_node a3c')
    policy = from_params(PolicyNodeConfig, policy_params)
    a3c = from_params(A3CConfig, a3c_params, prefix='a3c.', defaults=A3CConfig(observation_encoding=''))
    check_a3c(a3c)
    policy.serve(spec, a3c, 'the task')
    out = EngineConfigs(sim, policy, a3c)
    if variant not in launch_plan.NO_CURRICULUM:
        params = session.params('curriculum_node')
        known = _fields(CurriculumNodeConfig) + [f for f in _fields(TRLConfig) if f not in REWARD_PARAMETERS]
        refuse_unknown(params, known, '/**/curriculum_node')
        out.curriculum = from_params(CurriculumNodeConfig, params)
        out.trl = from_params(TRLConfig, params, skip=REWARD_PARAMETERS)
        served = spec.served({'num_actions': out.curriculum.num_actions,
                              'episode_counters': out.curriculum.episode_counters}, 'the task')
        out.curriculum.num_actions = served['num_actions']
        out.curriculum.episode_counters = list(served['episode_counters'])
    if variant == 'trl':
        params = session.params('tendency_node')
        refuse_unknown(params, _fields(TendencyNodeConfig), '/**/tendency_node')
        out.tendency = from_params(TendencyNodeConfig, params).serve(spec, 'the task')
    return out


# ---------------------------------------------------------------------------------------------- local drivers
def make_tasks(sim, envs: int = 1) -> list:
    """The tasks one sim_node with `sim`'s parameters and -p envs:=`envs` would host (seeded as it seeds them)."""
    from trl_sim.sim_envs import make_envs
    return make_envs(dataclasses.replace(sim, envs=envs))


class LocalEnv:
    """A trl_sim task as a worker lane's environment: the driver calls sim_node serves (reset, set_state, step)
    as method calls. `progress`: (extra, value at the task start, value at the goal), PolicyNodeConfig's
    progress measure; () = none. A step the task raises on (sim_node would answer it refused) ends the episode
    truncated, `driver_failures` in a row end the run: trl_learning.driver_faults, as in the suite."""

    def __init__(self, task, progress: tuple = (), driver_failures: int = 3):
        from trl_learning.driver_faults import StepFaults
        self.task, self._progress = task, tuple(progress)
        self.faults = StepFaults(driver_failures, logging.getLogger('trl.embedded.worker').warning,
                                 (ValueError, RuntimeError))

    def reset_to(self, start):
        observation = self.task.reset() if start is None else self.task.set_state(start)
        self.faults.seen(observation)
        return observation

    def step(self, action: int):
        return self.faults.take(lambda: self.task.step(int(action)))

    def progress(self) -> Optional[float]:
        from trl_learning.task_start_eval import progress_fraction
        return progress_fraction(self.task.get_state(), self._progress, self.task.name) if self._progress else None


_PROCESS = {}  # a worker process's tasks (one sim node's worth: its E lanes)


@dataclasses.dataclass
class LocalEnvFactory:
    """env_factory of A3C.train: lane `lane`'s LocalEnv. The first call in a worker process binds the worker's pipe
    (trl_learning.local_links.bind_worker) and makes the E tasks its sim node would host."""

    sim: object
    envs_per_worker: int
    worker_ends: list
    progress: tuple = ()
    driver_failures: int = 3
    log_file: str = ''  # where the worker's warnings go (a failed step): the run's logs/policy_node.log

    def __call__(self, lane: int) -> LocalEnv:
        from trl_learning.local_links import bind_worker
        worker, k = divmod(lane, self.envs_per_worker)
        if _PROCESS.get('worker') != worker:
            bind_worker(worker, self.worker_ends[worker])
            logger = logging.getLogger('trl.embedded.worker')
            if self.log_file and not logger.handlers:  # appended to by every worker: one short line at a time
                handler = logging.FileHandler(self.log_file)
                handler.setFormatter(logging.Formatter(f'[%(levelname)s] [%(created).9f] [policy_worker{worker}]: '
                                                       f'%(message)s'))
                logger.addHandler(handler)
                logger.propagate = False
            _PROCESS.update(worker=worker, tasks=make_tasks(self.sim, self.envs_per_worker))
        return LocalEnv(_PROCESS['tasks'][k], self.progress, self.driver_failures)


@dataclasses.dataclass
class LocalShaperFactory:
    """A HybridReward per lane, its hints computed in the worker (LocalHints) when the variant uses them."""

    trl_config: object
    max_episode_steps: int
    observation_encoding: str
    hints: object = None

    def __call__(self):
        from trl_learning.hybrid_reward import HybridReward
        return HybridReward(self.trl_config, self.max_episode_steps, self.hints, self.observation_encoding)


@dataclasses.dataclass
class LocalHookFactory:
    submit: bool

    def __call__(self, lane: int):
        from trl_learning.local_links import LocalOutcomeSink
        return LocalOutcomeSink(self.submit)


# ---------------------------------------------------------------------------------------------- logs
def node_logger(run_dir: pathlib.Path, name: str) -> logging.Logger:
    """logs/<name>.log, in the suite's log line format ([LEVEL] [time] [node]: message)."""
    logger = logging.getLogger(f'trl.embedded.{run_dir.resolve()}.{name}')
    logger.setLevel(logging.INFO)
    logger.propagate = False
    if not logger.handlers:
        (run_dir / 'logs').mkdir(parents=True, exist_ok=True)
        handler = logging.FileHandler(run_dir / 'logs' / f'{name}.log')
        handler.setFormatter(logging.Formatter(f'[%(levelname)s] [%(created).9f] [{name}]: %(message)s'))
        logger.addHandler(handler)
    return logger


def close_loggers(run_dir: pathlib.Path) -> None:
    prefix = f'trl.embedded.{run_dir.resolve()}.'
    for name in [n for n in logging.root.manager.loggerDict if n.startswith(prefix)]:
        logger = logging.getLogger(name)
        for handler in list(logger.handlers):
            handler.close()
            logger.removeHandler(handler)


# ---------------------------------------------------------------------------------------------- the run
class StopFlag:
    """Ctrl-C and SIGTERM set it (the suite's nodes stop the same way): the workers finish their update, policy.pt
    is saved, the launcher says how to continue. `again` is set by the next one (it skips the final
    evaluation)."""

    def __init__(self):
        self.event, self.again = threading.Event(), threading.Event()
        self.previous = {}

    def _stop(self, *_) -> None:
        (self.again if self.event.is_set() else self.event).set()

    def __enter__(self) -> 'StopFlag':
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self.previous[sig] = signal.signal(sig, self._stop)
        return self

    def __exit__(self, *exc) -> None:
        for sig, handler in self.previous.items():
            signal.signal(sig, handler)


class CurriculumSide:
    """What the curriculum and tendency nodes hold, in this process: the service the workers' tickets come from,
    the loop's thread, the tendency service and its published weights (variant trl)."""

    def __init__(self, run_dir: pathlib.Path, configs: EngineConfigs, ctx, spec):
        from trl_learning.curriculum_files import RunLog, read_resume
        from trl_learning.curriculum_service import CurriculumService
        from trl_learning.local_links import SharedTendencyWeights, follow_status
        cur, self.configs, self.run_dir = configs.curriculum, configs, run_dir
        self.log = node_logger(run_dir, 'curriculum_node')
        self.run_log = RunLog(run_dir)
        self.resume = read_resume(run_dir / 'curriculum.json')  # a corrupt one is refused now, naming it
        self.tendency = self.weights = self.inputs = None
        follow = None
        if configs.tendency is not None:
            self.tendency, self.inputs = self._tendency_service(configs.tendency)
            self.weights = SharedTendencyWeights(ctx, self.inputs.net_shape)
            self.tendency.on_weights = lambda: self.weights.publish(self.tendency.classifier)
            self.tendency.load()  # tendency.pt of a resumed run (its weights published)
            follow = follow_status(self.tendency)
        self._status_lock = threading.Lock()

        def on_change(status):
            with self._status_lock:
                self.run_log.status(status)
                if follow is not None:
                    follow(status)
        self.service = CurriculumService.for_node(configs.trl.mastery_threshold, cur, on_change)
        on_change(self.service.status())
        self.thread = threading.Thread(target=self._loop, name='trl_loop', daemon=True)

    def _tendency_service(self, cfg):
        from trl_learning.tendency import TendencyClassifier
        from trl_learning.tendency_inputs import ClassifierInputs
        from trl_learning.tendency_service import TendencyService
        inputs = ClassifierInputs(cfg.obs_shape, cfg.received_encoding, cfg.observation_encoding,
                                  cfg.max_request_observations)
        classifier = TendencyClassifier(inputs.net_shape, cfg.hint_mapping, cfg.learning_rate, cfg.epochs,
                                        seed=cfg.seed, max_observations=cfg.max_train_observations)
        service = TendencyService(classifier, cfg.hint_mapping, self.run_dir / 'tendency.pt', True,
                                  node_logger(self.run_dir, 'tendency_node'))
        return service, inputs

    def hints(self):
        """The workers' hint_fn (variant trl), else None."""
        if self.weights is None:
            return None
        from trl_learning.local_links import LocalHints
        cfg = self.configs.tendency
        return LocalHints(self.weights, cfg.obs_shape, cfg.received_encoding, cfg.observation_encoding,
                          cfg.hint_mapping)

    def start(self) -> None:
        self.thread.start()

    def _loop(self) -> None:
        from trl_learning.curriculum_run import open_env, run_to_the_end
        from trl_learning.driver_env import TaskDriver
        from trl_learning.local_links import LocalTendency
        cfg = self.configs.curriculum
        try:
            template, env, keyframes = open_env(TaskDriver(make_tasks(self.configs.sim)[0]), cfg)
            tendency = None
            if self.tendency is not None:
                tendency = LocalTendency(self.tendency, self.service, self.log, closed=lambda: self.service.closed)
        except Exception as exc:  # a refused goal: the status says why, the launcher stops the run
            self.log.error(f'curriculum failed: {type(exc).__name__}: {exc}')
            self.service.finish('failed', f'{type(exc).__name__}: {exc}')
            return
        run_to_the_end(env, self.service, self.configs.trl, self.run_log, self.log, final_window=cfg.final_window,
                       tendency=tendency, keyframes=keyframes, resume_data=self.resume, template=template)

    def close(self) -> None:
        self.service.close()
        if self.thread.ident is not None:  # started (a run refused while starting never did)
            self.thread.join(timeout=10)


def _baseline_parts(policy, a3c_config, env: LocalEnv, log) -> dict:
    """The demonstration of a learning-from-demonstration baseline, every state placed on a task (one it refuses:
    ValueError naming it), and what the baseline changes of the workers (as the policy node does)."""
    from trl_learning.demonstrations import baseline_parts, load_demonstration
    template = env.task.get_state()
    states, observations = load_demonstration(policy.demonstration_dir, template, env.reset_to)
    log.info(f'baseline {policy.baseline}: a demonstration of {len(states)} trajectories, '
             f'{sum(map(len, states))} states, each placed on the task')
    return baseline_parts(policy.baseline, states, observations, a3c_config.observation_encoding, a3c_config.gamma,
                          policy.demo_task_start_share, policy.pbrs_sigma, policy.pbrs_scale)


def _spec_of(sim):
    from trl_common.task_types import LEARNER_IMAGES
    task = make_tasks(sim)[0]
    spec = task.spec()
    if LEARNER_IMAGES.get(spec.image_encoding) != spec.image_encoding:
        raise ValueError(f'task {spec.name}: its images are {spec.image_encoding}, which the learner converts on '
                         f'arrival; the embedded engine hands observations on unconverted (the task\'s own)')
    return task, spec


def _policy_parts(configs: EngineConfigs, desk, hints, log_file: str) -> dict:
    from trl_learning.local_links import LocalStartSource
    policy = configs.policy
    return dict(env_factory=LocalEnvFactory(configs.sim, configs.a3c.envs_per_worker, desk.worker_ends,
                                            policy.progress_measure(), policy.driver_failures, log_file),
                shaper_factory=LocalShaperFactory(policy.trl_config(), policy.max_episode_steps,
                                                  configs.a3c.observation_encoding, hints),
                start_source=LocalStartSource(), hook_factory=LocalHookFactory(submit=hints is not None))


def train_embedded(run_dir: pathlib.Path, cfg: launch_plan.RunSpec, budget_s: float, eval_episodes: int,
                   resumed: bool, no_final_eval: bool = False) -> int:
    """A prepared run folder (trl_tools.train.prepare) trained on the embedded engine; the exit code of `trl
    train` (0 mastered, 1 not or failed, 2 refused input, 130 Ctrl-C)."""
    try:
        return _train_embedded(run_dir, cfg, budget_s, eval_episodes, resumed, no_final_eval)
    finally:
        close_loggers(run_dir)


def _train_embedded(run_dir: pathlib.Path, cfg: launch_plan.RunSpec, budget_s: float, eval_episodes: int,
                    resumed: bool, no_final_eval: bool) -> int:
    import torch
    from trl_learning.a3c import A3C
    from trl_learning.networks import encode_observation
    from trl_learning.policy_run import PolicyRun
    from trl_learning.task_start_eval import CURVE_FILE, TaskStartCurve
    from trl_learning.local_links import TicketDesk
    variant = cfg.launch.variant
    session = launch_plan.session_config(cfg, run_dir)
    try:
        sim = _sim_config(session)
        task, spec = _spec_of(sim)
        configs = read_configs(session, spec, variant)
    except ValueError as exc:
        print(f'trl train: {exc}', file=sys.stderr)
        return 2
    torch.set_num_threads(1)  # the workers' rule: one torch thread a process, so three do not fight for 2 cores
    ctx = multiprocessing.get_context('spawn')
    log = node_logger(run_dir, 'policy_node')
    run_end.announce(cfg, run_dir, resumed, 'embedded')
    side = desk = None
    watch = run_end.RunWatch(run_dir, cfg, budget_s)
    verdict = []
    with StopFlag() as stop:
        try:
            side = CurriculumSide(run_dir, configs, ctx, spec) if configs.curriculum is not None else None
            probe = LocalEnv(task, configs.policy.progress_measure())
            shape = encode_observation(probe.reset_to(None), configs.a3c.observation_encoding).shape
            probe.progress()  # a progress_extra the task's states lack: refused now (exit 2), as the policy node
            a3c = A3C(configs.a3c, shape, configs.policy.num_actions)
            baseline = _baseline_parts(configs.policy, configs.a3c, probe, log) if configs.policy.baseline else {}
            desk = TicketDesk(ctx, configs.a3c.workers, side.service if side else None,
                              (side.tendency, side.inputs) if side and side.tendency else None, log).start()
            parts = _policy_parts(configs, desk, side.hints() if side else None,
                                  str(run_dir.resolve() / 'logs' / 'policy_node.log'))
            parts.update(baseline)
            run = PolicyRun(a3c, run_dir, configs.policy.variant, configs.policy.stats_window, log,
                            tensorboard=configs.policy.tensorboard)
            curve = TaskStartCurve(run_dir / CURVE_FILE, configs.policy.eval_every_steps,
                                   configs.policy.eval_episodes)
            curve.on_point = run.on_task_start
            if side is not None:
                side.start()
            log.info(f'training: {configs.a3c.workers} workers x {configs.a3c.envs_per_worker} environments '
                     f'(embedded), variant {configs.policy.variant}, input {a3c.model.input_shape}')
            last = [0.0]

            def should_stop() -> bool:
                if stop.event.is_set() or verdict:
                    return True
                if time.monotonic() - last[0] >= 0.2:
                    last[0] = time.monotonic()
                    found = watch.check()
                    if found is not None:
                        verdict.append(found)
                return bool(verdict)

            def train(steps, checkpoint):
                a3c.train(steps=steps, **parts, outcome_sink=run.on_outcome, timeout_s=10 ** 9,
                          should_stop=should_stop, curve=curve, checkpoint=checkpoint)
            run.train(train, configs.policy.checkpoint_every_steps, configs.policy.max_env_steps, should_stop)
        except ValueError as exc:  # a refused goal, keyframe or demonstration state: as a node's exit 2
            print(f'trl train: {exc}', file=sys.stderr)
            return 2
        except Exception as exc:  # a worker that died (A3C.train raises its error): as the policy node's exit 1
            log.error(traceback.format_exc())
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else ''
            print(f'trl train: the embedded run failed: {type(exc).__name__}: {first} (log: {run_dir}/logs/'
                  f'policy_node.log)', file=sys.stderr)
            return 1
        finally:
            try:
                if side is not None:
                    side.close()
            finally:
                if desk is not None:
                    desk.close()
        wall = watch.elapsed()
        if verdict and verdict[0][0] == 'failed' and not stop.event.is_set():
            print(verdict[0][1], flush=True)
            return 1
        if stop.event.is_set():
            print('', flush=True)
            ended, resumable = run_end.STOPPED, True
        elif verdict:
            ended, resumable = verdict[0][1], verdict[0][0] == 'out_of_time'
        else:
            ended, resumable = f'the budget of {configs.policy.max_env_steps:,} env steps is spent', False
        steps = run_end.finished_steps(run_dir)
        result, final_eval = None, run_end.final_eval_skipped(run_dir, no_final_eval)
        if final_eval is None:
            run_end.announce_final_eval(ended, wall, steps)
            cut = stop.again.is_set if ended == run_end.STOPPED else stop.event.is_set  # a stop while it runs
            try:
                result = evaluate_run(run_dir, configs, eval_episodes, cut)
                final_eval = 'done' if result is not None else run_end.SKIPPED_BY_STOP
            except (ValueError, OSError, RuntimeError) as exc:  # a checkpoint that does not load, a task fails
                print(f'trl train: the final evaluation failed: {type(exc).__name__}: {exc}', file=sys.stderr)
                final_eval = 'failed'
            if final_eval == run_end.SKIPPED_BY_STOP and ended != run_end.STOPPED:
                ended, resumable = run_end.STOPPED, True  # the first stop came in the evaluation
    return run_end.judge(run_dir, cfg, wall, steps, ended, result, launch_plan.mastery_threshold(cfg),
                         'embedded', final_eval, resumable)


def _sim_config(session: launch_plan.RunSpec):
    from trl_sim.sim_config import SimNodeConfig
    params = session.params('sim_node')
    refuse_unknown(params, _fields(SimNodeConfig), '/**/sim_node')
    return from_params(SimNodeConfig, params)


def evaluate_run(run_dir: pathlib.Path, configs: EngineConfigs, episodes: int, should_stop=None,
                 out_name: str = 'eval.json', sim=None, progress: Optional[tuple] = None) -> Optional[dict]:
    """policy.pt from the task start, `episodes` episodes on a task of `sim` (default: the run's), written to
    run_dir/<out_name> (trl_learning.policy_run.evaluate_checkpoint); None when a stop cut it short."""
    from trl_learning.a3c import A3C
    from trl_learning.networks import encode_observation
    from trl_learning.policy_run import evaluate_checkpoint
    policy = configs.policy
    env = LocalEnv(make_tasks(sim or configs.sim)[0], policy.progress_measure() if progress is None else progress,
                   policy.driver_failures)
    shape = encode_observation(env.reset_to(None), configs.a3c.observation_encoding).shape
    result = evaluate_checkpoint(A3C(configs.a3c, shape, policy.num_actions), env, run_dir, episodes, should_stop,
                                 out_name)
    return result if result.get('complete', True) else None


def evaluate_embedded(run_dir: pathlib.Path, cfg: launch_plan.RunSpec, episodes: int,
                      task: Optional[str] = None) -> Optional[dict]:
    """`trl eval RUN --engine embedded [--task T]`: as the suite's run_eval, in this process."""
    session = launch_plan.session_config(cfg, run_dir)
    sim = _sim_config(session)
    _, spec = _spec_of(sim)
    configs = read_configs(session, spec, 'plain_a3c')
    progress = None
    if task:
        sim = dataclasses.replace(sim, task=task)
        progress = run_end.progress_of(task)
    with StopFlag() as stop:
        result = evaluate_run(run_dir, configs, episodes, stop.event.is_set, run_end.eval_file(task), sim, progress)
    if stop.event.is_set():
        raise KeyboardInterrupt  # an evaluation cut short by Ctrl-C: `trl eval` exits 130, as the suite's
    return result
