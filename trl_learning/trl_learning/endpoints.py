"""Where an A3C worker finds the other nodes, and how long it waits for them (no rclpy).

Drivers by lane: with `envs_per_worker` E, worker w acts for lanes w * E + k (k = 0 .. E - 1), and lane k's
driver is `sim_node_format` with {worker} = w, {env} = k and {lane} = w * E + k. A format that names neither
{env} nor {lane} (the default, /trl/worker{worker}/sim_node) is worker w's sim node, and with E > 1 lane k is its
environment k, the namespace env<k> under it (a sim_node started with -p envs:=E serves /trl/worker0/sim_node/env0/
step ...). E robots, one driver each: a format with {lane} (/robot{lane}/driver) or {worker} and {env}.

Batched stepping: in that default mapping with E > 1, lane k's environment is environment k of worker w's sim
node `batch_node(w)`, and a sim node that serves ~/step_batch steps all its lanes in one call. Which lanes do is
decided once at start (trl_learning.ros.workers.check_drivers, into `step_batch_lanes`); every other lane steps
its own driver's ~/step.
"""
import dataclasses
from typing import Optional, Tuple

from trl_common.driver_timeouts import DriverTimeouts

PLACEHOLDERS = ('worker', 'env', 'lane')
HINT_SOURCES = ('weights', 'evaluate')  # where a worker's tendency hints come from (PolicyNodeConfig.hint_source)


def driver_prefix(sim_node_format: str, worker: int, env: int = 0, envs_per_worker: int = 1) -> str:
    """The driver of worker `worker`'s lane `env` (see the module's text)."""
    if envs_per_worker > 1 and '{env}' not in sim_node_format and '{lane}' not in sim_node_format:
        sim_node_format = sim_node_format.rstrip('/') + '/env{env}'
    return sim_node_format.format(worker=worker, env=env, lane=worker * envs_per_worker + env)


def check_sim_node_format(sim_node_format: str) -> None:
    """ValueError naming the parameter when the format would not give every lane a driver of its own: it needs
    {worker} or {lane}, and no placeholder but {worker}, {env}, {lane}."""
    try:
        sim_node_format.format(worker=0, env=0, lane=0)
    except (KeyError, IndexError, ValueError) as exc:
        raise ValueError(f'parameter sim_node_format = {sim_node_format!r}: placeholders are {{worker}}, {{env}} '
                         f'and {{lane}} only ({type(exc).__name__}: {exc})') from None
    if '{worker}' not in sim_node_format and '{lane}' not in sim_node_format:
        raise ValueError(f'parameter sim_node_format = {sim_node_format!r}: must contain {{worker}} (or {{lane}}: '
                         f'one driver per environment)')


@dataclasses.dataclass
class Endpoints:
    """Where a worker finds the other nodes (fully qualified service prefixes)."""

    sim_node_format: str = '/trl/worker{worker}/sim_node'
    curriculum: str = '/trl/curriculum_node'   # '' = no curriculum: every episode starts at the task start
    tendency: str = '/trl/tendency_node'       # '' = no tendency hints, no submitted episodes
    submit_episodes: bool = True               # hand labelled episodes to the tendency node (variant trl)
    # a call with no answer to any attempt in this time: its node is gone, the error names it
    timeout_s: float = 30.0
    # an attempt without a reply after this long is sent again (same request_id); each further wait doubles, up to
    # timeout_s in all
    retry_after_s: float = 1.0
    sample_retry_s: float = 0.05               # wait between SampleStart calls while there is no start
    envs_per_worker: int = 1                   # E: lanes per worker (a3c.envs_per_worker)
    # lanes that step through their sim node's ~/step_batch (one call per worker step), set by check_drivers
    step_batch_lanes: Tuple[int, ...] = ()
    # a step the driver refuses, or does not answer within its deadline (step_s), ends the lane's episode as
    # truncated (and it is reported as any episode); this many failed steps in a row stop the run with its error
    driver_failures: int = 3
    # each driver service's deadline (the policy node's *_timeout_s parameters); None: timeout_s for them too
    driver_timeouts: Optional[DriverTimeouts] = None
    # (extra, value at the task start, value at the goal): the task-start evaluation's progress measure
    # (PolicyNodeConfig.progress_extra); () = off
    progress: Tuple = ()
    # where the workers' tendency hints come from (PolicyNodeConfig.hint_source): 'weights' or 'evaluate'
    hint_source: str = 'weights'

    def batch_node(self, worker: int) -> Optional[str]:
        """Worker `worker`'s multi-environment sim node, whose environment k is lane k (the default mapping with
        E > 1), or None where the lanes' drivers are not environments of one node (E = 1, {env} or {lane})."""
        if self.envs_per_worker == 1 or '{env}' in self.sim_node_format or '{lane}' in self.sim_node_format:
            return None
        return self.sim_node_format.format(worker=worker).rstrip('/')

    def driver(self, lane: int) -> str:
        """The driver prefix of lane `lane` (= worker * E + k)."""
        e = self.envs_per_worker
        return driver_prefix(self.sim_node_format, lane // e, lane % e, e)

    def worker_of(self, lane: int) -> int:
        return lane // self.envs_per_worker
