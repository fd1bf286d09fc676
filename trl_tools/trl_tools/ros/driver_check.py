"""`trl driver check NAMESPACE`: the robot-driver contract (docs/node_graph.md) as a runnable checker, as
Gymnasium's env_checker is for environments. Each check is one row: pass or FAIL, with the reason.

The checks move the driver (reset, steps, set_state): run it on a driver that may move, before training.
"""
import dataclasses
import math
import time
from typing import Callable, List, Optional

import numpy as np


@dataclasses.dataclass
class Check:
    name: str
    ok: bool
    detail: str


class _Failed(Exception):
    pass


def _need(cond: bool, reason: str) -> None:
    if not cond:
        raise _Failed(reason)


class DriverChecker:
    """The checks, in order; each gets the driver as the previous ones left it. `run()` returns the rows."""

    def __init__(self, namespace: str, timeout_s: float = 10.0):
        from trl_common.ros.driver_client import DriverClient
        from trl_common.ros.service_link import ServiceLink
        self.namespace = namespace.rstrip('/')
        self.link = ServiceLink('trl_driver_check', timeout_s=timeout_s, retry_after_s=min(1.0, timeout_s))
        self.driver = DriverClient(self.link, self.namespace)
        self.timeout_s = timeout_s
        self.spec = None
        self.latency = {}

    def close(self) -> None:
        self.link.close()

    # ------------------------------------------------------------------ helpers
    def _timed(self, what: str, call: Callable):
        t0 = time.monotonic()
        out = call()
        self.latency.setdefault(what, []).append(time.monotonic() - t0)
        return out

    def _state(self):
        from trl_common.ros.convert import state_from_msg
        return state_from_msg(self._timed('get_state', self.driver.get_state).state)

    def _refused(self, call: Callable, what: str) -> str:
        """`call` must be refused (success = false, with a message) and leave the state as it was."""
        from trl_common.ros.driver_client import DriverRefused
        before = self._state().vector()
        try:
            call()
        except DriverRefused as exc:
            after = self._state().vector()
            _need(before.shape == after.shape and np.allclose(before, after, equal_nan=True),
                  f'{what}: refused, but the state changed')
            _need(bool(str(exc).split('refused:', 1)[-1].strip()), f'{what}: refused without a message')
            return str(exc).split('refused: ', 1)[-1]
        raise _Failed(f'{what}: accepted (success = true); the contract says refuse it')

    def _image(self, observation, where: str):
        from trl_common.ros.convert import image_from_msg
        try:
            image = image_from_msg(observation.image)
        except ValueError as exc:
            raise _Failed(f'{where}: {exc}') from exc
        spec = self.spec
        _need(observation.image.encoding == spec.image_encoding,
              f'{where}: image encoding {observation.image.encoding!r}, the task spec says {spec.image_encoding!r}')
        _need(tuple(image.shape) == tuple(spec.observation_shape),
              f'{where}: image of shape {list(image.shape)}, the task spec says {list(spec.observation_shape)}')
        return image

    # ------------------------------------------------------------------ the checks
    def check_services(self) -> str:
        from trl_msgs.srv import GetState, Reset, SetState, Step
        clients = {name: self.link.client(t, f'{self.namespace}/{name}')
                   for name, t in (('reset', Reset), ('set_state', SetState), ('step', Step),
                                   ('get_state', GetState))}
        deadline = time.monotonic() + self.timeout_s
        while not all(c.service_is_ready() for c in clients.values()) and time.monotonic() < deadline:
            self.link.executor.spin_once(timeout_sec=0.05)
        missing = [n for n, c in clients.items() if not c.service_is_ready()]
        _need(not missing, f'no service {", ".join(f"{self.namespace}/{m}" for m in missing)} after '
                           f'{self.timeout_s:.0f} s')
        return 'reset, set_state, step, get_state'

    def check_task_spec(self) -> str:
        from trl_common.ros.task_spec import receive_task_spec
        try:
            self.spec = receive_task_spec(self.link.node, self.link.executor, f'{self.namespace}/task_spec',
                                          self.timeout_s)
        except (ValueError, RuntimeError) as exc:
            raise _Failed(str(exc)) from exc
        s = self.spec
        return (f'{s.name}: {s.num_actions} actions, {s.image_encoding} {list(s.observation_shape)}, '
                f'{s.observation_encoding}, max_steps {s.max_steps}, episode counters '
                f'{list(s.episode_counters)}')

    def check_reset(self) -> str:
        r = self._timed('reset', self.driver.reset)
        self._image(r.observation, 'reset')
        state = self._state()
        _need(all(math.isfinite(v) for v in state.vector()), 'get_state after reset: a value is not finite')
        missing = [n for n in self.spec.episode_counters if n not in state.extra_names]
        _need(not missing, f"the task spec's episode_counters {missing} are not extras of get_state's state "
                           f"{list(state.extra_names)}")
        return f'{len(state.vector())} state values, image as the task spec says'

    def check_actions(self) -> str:
        for action in range(self.spec.num_actions):
            self._timed('reset', self.driver.reset)
            r = self._timed('step', lambda: self.driver.step(action))
            self._image(r.observation, f'step({action})')
            _need(not (r.terminated and r.truncated), f'step({action}): terminated and truncated both set')
            _need('task' in list(r.reward.names) or not r.reward.names,
                  f'step({action}): reward terms {list(r.reward.names)} have no "task" term')
            _need(math.isfinite(r.reward.total), f'step({action}): reward {r.reward.total} is not finite')
        return f'every action of 0..{self.spec.num_actions - 1} steps'

    def check_bad_action(self) -> str:
        n = self.spec.num_actions
        reason = self._refused(lambda: self.driver.step(n), f'step({n}), out of range')
        return f'step({n}) refused: {reason[:60]}'

    def check_round_trip(self) -> str:
        from trl_common.ros.convert import state_to_msg
        self.driver.reset()
        for _ in range(3):
            self.driver.step(0)
        here = self._state()
        self.driver.reset()
        self._timed('set_state', lambda: self.driver.set_state(state_to_msg(here)))
        back = self._state()
        _need(back.vector().shape == here.vector().shape, 'get_state after set_state has another shape')
        err = float(np.max(np.abs(back.vector() - here.vector()))) if len(here.vector()) else 0.0
        _need(err <= 1e-6, f'get_state -> set_state -> get_state differs by {err:.3g}')
        return f'get_state -> set_state -> get_state equal (max difference {err:.1e})'

    def check_bad_states(self) -> str:
        import dataclasses as dc
        from trl_common.ros.convert import state_to_msg
        here = self._state()
        values = list(here.extra_values)
        cases = []
        if here.joint_names:
            cases.append(('a NaN joint position', dc.replace(here, joint_positions=[math.nan] + list(
                here.joint_positions[1:]))))
            cases.append(('positions of another length', dc.replace(here, joint_positions=list(
                here.joint_positions) + [0.0])))
            cases.append(('an unknown joint', dc.replace(here, joint_names=['no_such_joint'] + list(
                here.joint_names[1:]))))
        if here.extra_names:
            cases.append(('an infinite extra', dc.replace(here, extra_values=[math.inf] + values[1:])))
            cases.append(('an unknown extra', dc.replace(here, extra_names=['no_such_extra'] + list(
                here.extra_names[1:]))))
        if here.object_names:
            cases.append(('an unknown object', dc.replace(here, object_names=['no_such_object'] + list(
                here.object_names[1:]))))
        _need(bool(cases), 'the state has no joints, extras or objects to check')
        for what, state in cases:
            self._refused(lambda s=state: self.driver.set_state(state_to_msg(s)), f'set_state with {what}')
        return f'{len(cases)} bad states refused, the state unchanged'

    def check_episode_end(self) -> str:
        self.driver.reset()
        for t in range(1, self.spec.max_steps + 2):
            r = self._timed('step', lambda: self.driver.step(t % self.spec.num_actions))
            _need(not (r.terminated and r.truncated), f'step {t}: terminated and truncated both set')
            if r.terminated or r.truncated:
                _need(t <= self.spec.max_steps, f'the episode went on past max_steps = {self.spec.max_steps}')
                return f'ended {"terminated" if r.terminated else "truncated"} after {t} steps'
        raise _Failed(f'no terminated or truncated after max_steps = {self.spec.max_steps} steps')

    def latency_row(self) -> Check:
        parts = [f'{name} median {1000 * float(np.median(v)):.1f} ms' for name, v in sorted(self.latency.items())]
        worst = max((max(v) for v in self.latency.values()), default=0.0)
        ok = worst < self.timeout_s
        return Check('latency', ok, ', '.join(parts) + ('' if ok else f'; slowest {worst:.1f} s'))

    def run(self) -> List[Check]:
        rows = []
        for name, check in (('services', self.check_services), ('task spec', self.check_task_spec),
                            ('reset', self.check_reset), ('actions', self.check_actions),
                            ('bad action', self.check_bad_action), ('round trip', self.check_round_trip),
                            ('bad states', self.check_bad_states), ('episode end', self.check_episode_end)):
            try:
                rows.append(Check(name, True, check()))
            except _Failed as exc:
                rows.append(Check(name, False, str(exc)))
            except Exception as exc:  # a driver that dies or times out mid-check: the row says so
                rows.append(Check(name, False, f'{type(exc).__name__}: {exc}'))
            if not rows[-1].ok and name in ('services', 'task spec'):
                break  # nothing else can be checked
        rows.append(self.latency_row())
        return rows


def format_table(namespace: str, rows: List[Check]) -> str:
    width = max(len(r.name) for r in rows)
    lines = [f'trl driver check {namespace}']
    lines += [f'  {"pass" if r.ok else "FAIL"}  {r.name:<{width}}  {r.detail}' for r in rows]
    failed = [r.name for r in rows if not r.ok]
    lines.append(f'{len(rows) - len(failed)} of {len(rows)} checks passed' + (f'; failed: {", ".join(failed)}'
                                                                              if failed else ''))
    return '\n'.join(lines)


def check_driver(namespace: str, timeout_s: float = 10.0) -> Optional[List[Check]]:
    checker = DriverChecker(namespace, timeout_s)
    try:
        return checker.run()
    finally:
        checker.close()
