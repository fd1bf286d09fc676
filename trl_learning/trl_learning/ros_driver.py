"""The calls a robot driver offers (trl_msgs Reset / SetState / Step / GetState), as the curriculum's StateDriver
(trl_learning.driver_env). sim_node serves them; so must any driver that replaces it."""
from trl_learning.ros_workers import WorkerLink
from trl_sim import ros_convert
from trl_sim.task_api import TaskState


class RosStateDriver:
    def __init__(self, link: WorkerLink, prefix: str, num_actions: int):
        from trl_msgs.srv import GetState, Reset, SetState, Step
        self.link, self.prefix, self.num_actions = link, prefix.rstrip('/'), num_actions
        self.Reset, self.SetState, self.Step, self.GetState = Reset, SetState, Step, GetState
        self.step_request = Step.Request()

    def _call(self, srv, name, request):
        response = self.link.call(srv, f'{self.prefix}/{name}', request)
        if not response.success:
            # a refused state or action is the caller's problem (ValueError), a dead driver is not
            raise ValueError(f'{self.prefix}/{name} refused: {response.message}')
        return response

    def reset(self) -> TaskState:
        return ros_convert.state_from_msg(self._call(self.Reset, 'reset', self.Reset.Request()).state)

    def set_state(self, state: TaskState) -> None:
        self._call(self.SetState, 'set_state', self.SetState.Request(state=ros_convert.state_to_msg(state)))

    def step(self, action: int) -> bool:
        self.step_request.action.discrete = int(action)
        return bool(self._call(self.Step, 'step', self.step_request).terminated)

    def get_state(self) -> TaskState:
        return ros_convert.state_from_msg(self._call(self.GetState, 'get_state', self.GetState.Request()).state)

