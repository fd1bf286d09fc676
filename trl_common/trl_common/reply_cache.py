"""Idempotent service calls: the server side of request ids (no rclpy).

Several clients on one rclpy service lose replies now and then (ros2/rmw#372, ros2/rcl#1163; 4 clients lost 33
of 38,366 step replies in 60 s here). A client that gets no reply sends the same request again with the same
`request_id`; a server that already acted on it must answer from its memory instead of acting twice (a step
applied twice would silently desynchronise the episode). `ReplyCache` is that memory: the last `size` answers by
request id. 0 means "no id" and is never cached, so simple clients keep working.

Our choice: a bounded, most-recent cache rather than a per-client sequence window. A retry follows its original
within seconds, while a cache of 256 answers spans far more calls than any client has in flight (a worker has at
most ~50 sends outstanding), and the server needs to know nothing about its clients.
"""
import collections
import threading


class ReplyCache:
    def __init__(self, size: int = 256):
        if size < 1:
            raise ValueError(f'ReplyCache size = {size}: must be >= 1')
        self.size = size
        self._answers = collections.OrderedDict()
        self._lock = threading.Lock()  # handlers of a multi-threaded executor share one cache
        self.hits = 0  # requests answered from memory (retries whose first reply was lost)

    def get(self, request_id: int):
        if not request_id:
            return None
        with self._lock:
            answer = self._answers.get(request_id)
            if answer is not None:
                self.hits += 1
                self._answers.move_to_end(request_id)
            return answer

    def put(self, request_id: int, answer) -> None:
        if not request_id:
            return
        with self._lock:
            self._answers[request_id] = answer
            self._answers.move_to_end(request_id)
            while len(self._answers) > self.size:
                self._answers.popitem(last=False)
