"""A robot driver stand-in for the tests: the four driver services at a prefix, in a context and a thread of its
own (in the test's process), whose step misbehaves on purpose.

step: 'ok' answers (a 9 x 9 mono8 Maze-code view, reward 0, never terminal); 'refuse' answers success = false
with a reason; 'flaky' refuses every second step (the 2nd, 4th, ...); 'silent' never sends its reply (a driver
that hangs or whose replies are all lost); 'lossy' loses the first reply to every request_id (the retry with
the same id is answered); 'slow' answers after `delay_s`. `reset_lost`: the replies to the first that many reset
calls (request_ids, retries included) never leave. `steps` counts the step requests it received (retries
included). reset, set_state and get_state always answer; reset and get_state report their state in `frame_id`,
and `set_frames` lists the frame of every state it was asked to set.
"""
import time

import numpy as np
from trl_msgs.srv import GetState, Reset, SetState, Step

from helpers.thread_node import ThreadNode
from trl_common.ros import convert


class StubDriver(ThreadNode):
    def __init__(self, prefix: str, step: str = 'ok', delay_s: float = 0.0, frame_id: str = '', reset_lost: int = 0):
        assert step in ('ok', 'refuse', 'flaky', 'silent', 'lossy', 'slow'), step
        super().__init__('stub_driver')
        self.delay_s, self.frame_id, self.set_frames = delay_s, frame_id, []
        self._replied, self._current = set(), None
        self.prefix, self.mode, self.steps = prefix.rstrip('/'), step, 0
        view = np.zeros((9, 9), dtype=np.uint8)
        view[4, 4] = 2  # an agent in the middle of free cells
        self.observation = convert.observation_msg(view, 'mono8')
        reset_service = self.node.create_service(Reset, f'{self.prefix}/reset', self._reset)
        self.reset_ids, self.reset_lost = [], reset_lost
        if reset_lost:
            send_reset = reset_service.send_response
            reset_service.send_response = lambda response, header: (
                None if self.reset_ids.index(self._reset_id) < reset_lost else send_reset(response, header))
        self.node.create_service(SetState, f'{self.prefix}/set_state', self._set_state)
        self.node.create_service(GetState, f'{self.prefix}/get_state', self._get_state)
        step_service = self.node.create_service(Step, f'{self.prefix}/step', self._step)
        if step == 'silent':
            step_service.send_response = lambda response, header: None  # the reply never leaves
        if step == 'lossy':
            send = step_service.send_response

            def lose_the_first(response, header):
                if self._current in self._replied:
                    send(response, header)
                self._replied.add(self._current)
            step_service.send_response = lose_the_first
        self.start(f'stub_driver {prefix}')

    def _reset(self, request, response):
        self._reset_id = int(request.request_id)
        if self._reset_id not in self.reset_ids:
            self.reset_ids.append(self._reset_id)
        response.observation, response.success = self.observation, True
        response.state.header.frame_id = self.frame_id
        return response

    def _set_state(self, request, response):
        self.set_frames.append(request.state.header.frame_id)
        response.observation, response.success = self.observation, True
        return response

    def _get_state(self, request, response):
        response.success = True
        response.state.header.frame_id = self.frame_id
        return response

    def _step(self, request, response):
        self.steps += 1
        self._current = int(request.request_id)
        if self.mode == 'slow':
            time.sleep(self.delay_s)
        if self.mode == 'refuse' or self.mode == 'flaky' and self.steps % 2 == 0:
            response.success, response.message = False, 'emergency stop pressed'
            return response
        response.observation, response.success = self.observation, True
        response.reward = convert.reward_msg({'task': 0.0})
        return response
