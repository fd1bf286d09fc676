"""The calls a robot driver offers (trl_msgs Reset / SetState / Step / GetState), as the curriculum's StateDriver
(trl_learning.driver_env). sim_node serves them; so must any driver that replaces it.

One lock guards the driver: the curriculum's walks (its loop thread) and the keyframe check of ~/set_keyframes
(a service callback, on a link of its own) never interleave inside one another's sequence of calls."""
import threading

from trl_common.ros import convert as ros_convert
from trl_common.ros.driver_client import DriverClient
from trl_common.ros.service_link import ServiceLink
from trl_common.task_types import TaskState


class RosStateDriver:
    """`frame_id`: the frame the driver reports its states in (the header of its reset / get_state answers;
    'world' until it has answered one): every state sent back to it, and every start state handed to the
    workers, carries that frame, not a fixed one. `timeouts`: each service's deadline (DriverTimeouts; None: the
    link's timeout_s)."""

    def __init__(self, link: ServiceLink, prefix: str, num_actions: int, timeouts=None):
        self.client, self.num_actions = DriverClient(link, prefix, timeouts), num_actions
        self.link, self.prefix = link, self.client.prefix
        self.lock = threading.RLock()
        self.frame_id = 'world'

    def _state(self, msg) -> TaskState:
        if msg.header.frame_id:
            self.frame_id = msg.header.frame_id
        return ros_convert.state_from_msg(msg)

    def state_msg(self, state: TaskState):
        return ros_convert.state_to_msg(state, frame_id=self.frame_id)

    def reset(self) -> TaskState:
        with self.lock:
            return self._state(self.client.reset().state)

    def set_state(self, state: TaskState, link=None) -> None:
        with self.lock:
            self.client.set_state(self.state_msg(state), link)

    def step(self, action: int) -> bool:
        with self.lock:
            return bool(self.client.step(action).terminated)

    def get_state(self, link=None) -> TaskState:
        with self.lock:
            return self._state(self.client.get_state(link).state)

    def try_states(self, states, link: ServiceLink, what: str = 'keyframe') -> None:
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


def keyframe_check_link(prefix: str, timeout_s: float, retry_after_s: float) -> ServiceLink:
    """The link on which ~/set_keyframes checks keyframes on the driver (a link belongs to one thread: the
    service thread's, not the loop's). Made with its two clients when the node starts, so that discovery happens
    then and not inside the first request (it took ~2 s, and the single-threaded node answers no worker
    meanwhile)."""
    from trl_msgs.srv import GetState, SetState
    link = ServiceLink('curriculum_keyframe_check', timeout_s, retry_after_s)
    link.client(SetState, f'{prefix.rstrip("/")}/set_state')
    link.client(GetState, f'{prefix.rstrip("/")}/get_state')
    return link
