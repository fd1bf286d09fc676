"""A minimal trl_msgs SetState/GetState server, run as its own OS process by the transport tests.

It exists to prove that trl_msgs services cross process boundaries over Fast DDS; it holds one TaskState
and refuses non-finite values with a message, like a driver must.
"""
import math
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from trl_msgs.msg import TaskState
from trl_msgs.srv import GetState, SetState


class TaskStateServer(Node):
    def __init__(self):
        super().__init__('task_state_server', namespace='trl_test')
        self._state = TaskState()
        self.create_service(SetState, '~/set_state', self._set)
        self.create_service(GetState, '~/get_state', self._get)

    def _set(self, request, response):
        values = list(request.state.joints.position) + list(request.state.extra_values)
        bad = [v for v in values if not math.isfinite(v)]
        if bad:
            response.success = False
            response.message = f'state holds non-finite value(s) {bad}; state unchanged'
            return response
        self._state = request.state
        response.success = True
        return response

    def _get(self, request, response):
        response.success = True
        response.state = self._state
        return response


def main(args=None):
    rclpy.init(args=args)
    node = TaskStateServer()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
