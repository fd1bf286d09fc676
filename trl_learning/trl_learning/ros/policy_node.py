"""policy_node: A3C (trl_learning.a3c) whose workers act through ROS 2 services only.

    ros2 run trl_learning policy_node --ros-args --params-file config/maze7.yaml -p run_dir:=runs/r1

Worker w steps its own sim node (or robot driver) at `sim_node_format.format(worker=w)` (~/reset, ~/set_state,
~/step; with a3c.envs_per_worker E > 1, lane k steps environment k of it, or the driver a format with {env} or
{lane} names: trl_learning.endpoints), takes start states from the curriculum node (~/sample_start), reports
every episode (~/report_outcome) and hands labelled episodes to the tendency node (~/submit); each worker computes
the tendency hints of the hybrid reward (Eq. 3) itself from the tendency node's latched ~/weights (hint_source
weights; 'evaluate': one ~/evaluate call per rollout). The node itself only spawns the workers,
publishes statistics and keeps the checkpoint.

Topic: ~/stats (trl_msgs/TrainingStats), once a second.
Files in run_dir: policy.pt (checkpoint every checkpoint_every_steps and at the end, atomic; a run with one
resumes from it), metrics.csv (one row per episode), task_start_eval.csv (every eval_every_steps env steps,
eval_episodes episodes from the task start: trl_learning.task_start_eval), eval.json (mode eval; eval_file).
mode eval: load run_dir/policy.pt, run eval_episodes episodes from the task start on worker 0's sim node
without learning, print and save the success rate, exit.
Ctrl-C or SIGTERM: the workers finish their update, the checkpoint is saved, exit 0.
"""
import dataclasses
import pathlib
import sys
import threading
import time

from trl_learning.a3c import A3C, A3CConfig
from trl_learning.networks import encode_observation
from trl_learning.policy_config import PolicyNodeConfig, check_a3c
from trl_learning.ros.workers import SimServiceEnv, WorkerLink, check_drivers, worker_parts
from trl_learning.policy_run import PolicyRun, evaluate_checkpoint
from trl_learning.task_start_eval import CURVE_FILE, TaskStartCurve
from trl_learning.trl_config import TRLConfig
from trl_common.ros.node_runtime import declare_checked, declare_config, run_working_node
from trl_common.typed_params import field_docs
from trl_common.ros.task_spec import receive_task_spec


def _descriptions():
    docs = field_docs(TRLConfig)
    docs.update(field_docs(PolicyNodeConfig))
    return docs


class PolicyNode:
    """Not an rclpy.Node subclass: the node is a member, so the training loop can own the main thread."""

    def __init__(self):
        import rclpy
        from trl_msgs.msg import TrainingStats
        self.node = rclpy.create_node('policy_node')
        self.config = declare_config(self.node, PolicyNodeConfig, descriptions=_descriptions()).validate()
        # observation_encoding '': the driver's task_spec's (set, it must agree with it)
        self.a3c_config = declare_checked(self.node, A3CConfig, 'a3c.', defaults=A3CConfig(observation_encoding=''))
        check_a3c(self.a3c_config)
        self.spec = None  # the driver's task, read from its task_spec at the start of train / evaluate
        self.run_dir = pathlib.Path(self.config.run_dir) if self.config.run_dir else None
        self.stats_pub = self.node.create_publisher(TrainingStats, '~/stats', 10)
        self.TrainingStats = TrainingStats
        self.stop = threading.Event()
        self.stats = None
        self.last_publish = 0.0
        self.run = None

    # ------------------------------------------------------------------ shared
    def _read_task_spec(self, link: WorkerLink) -> None:
        """The driver's task (lane 0's driver's ~/task_spec): the action count, step limit and observation
        encoding not set here come from it; one set here that differs ends the node (exit 2, naming it)."""
        topic = f'{link.endpoints.driver(0)}/task_spec'
        self.spec = receive_task_spec(link.node, link.executor, topic, self.config.service_timeout_s,
                                      should_stop=self.should_stop)
        self.config.serve(self.spec, self.a3c_config, topic)

    def _make_a3c(self, probe: SimServiceEnv) -> A3C:
        self._read_task_spec(probe.link)
        shape = encode_observation(probe.reset_to(None), self.a3c_config.observation_encoding).shape
        return A3C(self.a3c_config, shape, self.config.num_actions)

    def _probe(self):
        return WorkerLink(0, self.config.endpoints(self.a3c_config.envs_per_worker))

    def should_stop(self) -> bool:
        import rclpy
        return self.stop.is_set() or not rclpy.ok(context=self.node.context)

    def publish(self, force: bool = False) -> None:
        now = time.monotonic()
        if self.stats is None or (not force and now - self.last_publish < 1.0):
            return
        self.last_publish = now
        from trl_common.ros.convert import msg_from_fields
        self.stats_pub.publish(msg_from_fields(self.TrainingStats, self.stats.snapshot(now),
                                               self.node.get_clock().now().to_msg()))

    def on_outcome(self, outcome) -> None:
        self.run.on_outcome(outcome)
        self.publish()

    def _baseline_parts(self, env: SimServiceEnv) -> dict:
        """The demonstration (demonstration_dir), every state placed on lane 0's driver (one it refuses: a
        ValueError naming it, exit 2), and what the baseline changes of the workers."""
        from trl_common.ros.convert import state_from_msg
        from trl_common.ros.driver_client import DriverRefused
        from trl_learning.demonstrations import baseline_parts, load_demonstration
        cfg = self.config
        template = state_from_msg(env.driver.reset().state)

        def place(state):
            try:
                return env.reset_to(state)
            except DriverRefused as exc:
                raise ValueError(f'refused by {env.prefix}: {exc}') from exc
        states, observations = load_demonstration(cfg.demonstration_dir, template, place)
        self.node.get_logger().info(f'baseline {cfg.baseline}: a demonstration of {len(states)} trajectories, '
                                    f'{sum(map(len, states))} states, each placed on {env.prefix}')
        return baseline_parts(cfg.baseline, states, observations, self.a3c_config.observation_encoding,
                              self.a3c_config.gamma, cfg.demo_task_start_share, cfg.pbrs_sigma, cfg.pbrs_scale)

    # ------------------------------------------------------------------ train
    def train(self) -> int:
        cfg = self.config
        probe = self._probe()
        try:
            a3c = self._make_a3c(SimServiceEnv(probe))
            # every lane's driver, before any worker starts; the lanes stepped through their sim node's ~/step_batch
            batched = check_drivers(probe, probe.endpoints, self.a3c_config.workers)
            if probe.endpoints.progress:  # a progress_extra the driver's states lack: exit 2 now, naming it
                SimServiceEnv(probe).progress()
            baseline = self._baseline_parts(SimServiceEnv(probe)) if cfg.baseline else {}
        finally:
            probe.close()
        self.run = PolicyRun(a3c, self.run_dir, cfg.variant, cfg.stats_window, self.node.get_logger(),
                             tensorboard=cfg.tensorboard)
        self.stats = self.run.stats
        endpoints = dataclasses.replace(cfg.endpoints(self.a3c_config.envs_per_worker), step_batch_lanes=batched)
        how = f"lanes {list(batched)} step through their sim node's ~/step_batch" if batched else 'no batch'
        self.node.get_logger().info(f'training: {self.a3c_config.workers} workers x '
                                    f'{self.a3c_config.envs_per_worker} environments ({how}), variant '
                                    f'{cfg.variant}{", baseline " + cfg.baseline if cfg.baseline else ""}'
                                    f'{", curiosity (ICM)" if self.a3c_config.curiosity else ""}, input '
                                    f'{a3c.model.input_shape}')

        # the images the workers pass on are the drivers' as converted on arrival (bgr8 -> rgb8, 16UC1 -> 32FC1 ...)
        parts = worker_parts(endpoints, cfg.trl_config(), cfg.max_episode_steps, self.spec.learner_image,
                             self.a3c_config.observation_encoding)
        parts.update(baseline)

        curve = TaskStartCurve(self.run_dir / CURVE_FILE if self.run_dir else None, cfg.eval_every_steps,
                               cfg.eval_episodes)
        curve.on_point = self.run.on_task_start

        def train(steps, checkpoint):
            a3c.train(steps=steps, **parts, outcome_sink=self.on_outcome, timeout_s=10 ** 9,
                      should_stop=self.should_stop, curve=curve, checkpoint=checkpoint)
        try:
            self.run.train(train, cfg.checkpoint_every_steps, cfg.max_env_steps, self.should_stop)
        finally:
            self.publish(force=True)
        return 0

    # ------------------------------------------------------------------ eval
    def evaluate(self) -> int:
        cfg = self.config
        if not (self.run_dir / 'policy.pt').is_file():
            raise ValueError(f'{self.run_dir / "policy.pt"}: no policy checkpoint in run_dir')
        worker_link = self._probe()
        try:
            env = SimServiceEnv(worker_link)
            result = evaluate_checkpoint(self._make_a3c(env), env, self.run_dir, cfg.eval_episodes, self.should_stop,
                                         cfg.eval_file)
        finally:
            worker_link.close()
        progress = f', completion {100 * result["mean_progress"]:.0f} %' if 'mean_progress' in result else ''
        print(f'eval: {result["successes"]}/{result["episodes"]} episodes from the task start succeeded '
              f'({100 * result["success_rate"]:.0f} %), mean {result["mean_steps"]:.1f} steps{progress}', flush=True)
        return 0


def main(args=None) -> int:
    usage = ('usage: policy_node [--ros-args --params-file FILE -p run_dir:=DIR -p mode:=train|eval ...]\n'
             + __doc__.split('\n\n', 1)[1])
    # the main thread trains; Ctrl-C and SIGTERM set `stop`: the workers finish their update, the checkpoint is saved
    return run_working_node('policy_node', PolicyNode, lambda p: p.evaluate() if p.config.mode == 'eval' else p.train(),
                            usage, args)


if __name__ == '__main__':
    sys.exit(main())
