"""The calls a robot driver offers (trl_msgs Reset / SetState / Step / GetState), as the curriculum's StateDriver
(trl_learning.driver_env). sim_node serves them; so must any driver that replaces it.

One lock guards the driver: the curriculum's walks (its loop thread) and the keyframe check of ~/set_keyframes
(a service callback, on a link of its own) never interleave inside one another's sequence of calls."""
import threading

from trl_learning.ros.workers import WorkerLink
from trl_common.ros import convert as ros_convert
from trl_common.task_types import TaskState


class RosStateDriver:
    def __init__(self, link: WorkerLink, prefix: str, num_actions: int):
        from trl_msgs.srv import GetState, Reset, SetState, Step
        self.link, self.prefix, self.num_actions = link, prefix.rstrip('/'), num_actions
        self.Reset, self.SetState, self.Step, self.GetState = Reset, SetState, Step, GetState
        self.step_request = Step.Request()
        self.lock = threading.RLock()

    def _call(self, srv, name, request, link=None):
        with self.lock:
            response = (link or self.link).call(srv, f'{self.prefix}/{name}', request)
        if not response.success:
            # a refused state or action is the caller's problem (ValueError), a dead driver is not
            raise ValueError(f'{self.prefix}/{name} refused: {response.message}')
        return response

    def reset(self) -> TaskState:
        return ros_convert.state_from_msg(self._call(self.Reset, 'reset', self.Reset.Request()).state)

    def set_state(self, state: TaskState, link=None) -> None:
        self._call(self.SetState, 'set_state', self.SetState.Request(state=ros_convert.state_to_msg(state)), link)

    def step(self, action: int) -> bool:
        self.step_request.action.discrete = int(action)
        return bool(self._call(self.Step, 'step', self.step_request).terminated)

    def get_state(self, link=None) -> TaskState:
        return ros_convert.state_from_msg(self._call(self.GetState, 'get_state', self.GetState.Request(),
                                                     link).state)

    def try_states(self, states, link: WorkerLink, what: str = 'keyframe') -> None:
        """Place each state on the driver, then put the driver back exactly as it was (the walk in progress
        goes on undisturbed). ValueError naming the first state the driver refuses."""
        with self.lock:
            saved = self.get_state(link)
            try:
                for i, state in enumerate(states):
                    try:
                        self.set_state(state, link)
                    except ValueError as exc:
                        raise ValueError(f'{what} {i}: the driver refuses it: {exc}') from exc
            finally:
                self.set_state(saved, link)
