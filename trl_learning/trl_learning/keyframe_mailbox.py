"""Keyframes sent while the curriculum runs (curriculum_node's ~/set_keyframes, paper Alg. 3), no rclpy.

A request is checked when it comes, so that a bad keyframe is refused in the reply, naming it, and never
surfaces mid-run: the count (names match, at most `max_keyframes`), each keyframe completed into a state of the
driver's task (DriverCurriculumEnv.start_like against the driver's reset state), and each one placed on the
driver once (the driver is put back as it was). Accepted keyframes wait here until the loop takes them before
its next phase; a later request replaces an earlier one that was not taken yet.
"""
import threading
from typing import List, Optional, Sequence


class KeyframeMailbox:
    def __init__(self, max_keyframes: int):
        self.max_keyframes = max_keyframes
        self._lock = threading.Lock()
        self._new: Optional[List] = None
        self.env = self.template = self.driver = None

    def open(self, env, template, driver) -> None:
        """The loop's environment, the driver's reset state and the driver: requests are checked from now on."""
        self.env, self.template, self.driver = env, template, driver

    def submit(self, keyframes: Sequence, names: Sequence[str], link) -> str:
        """Check `keyframes` (TaskStates, maybe partial) and keep them for the next phase; the reply's message.
        ValueError naming the problem; nothing is kept then. `link`: the caller's thread's link to the driver."""
        if names and len(names) != len(keyframes):
            raise ValueError(f'{len(names)} names for {len(keyframes)} keyframes')
        if len(keyframes) > self.max_keyframes:
            raise ValueError(f'{len(keyframes)} keyframes: at most {self.max_keyframes} (parameter max_keyframes)')
        if self.template is None or self.driver is None:
            raise ValueError('the driver has not answered yet; try again when phase 1 has started')
        states = [self.env.start_like(key, self.template, f'keyframe {i}') for i, key in enumerate(keyframes)]
        self.driver.try_states(states, link)  # refused now, naming the keyframe, not mid-run
        with self._lock:
            self._new = states
        return f'{len(states)} keyframes, used from the next phase on' if states else 'keyframes off'

    def take(self):
        """The keyframes accepted since they were last taken (an empty list: keyframes off), or None."""
        with self._lock:
            new, self._new = self._new, None
        return new
