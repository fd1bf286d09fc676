"""`trl driver record-goal NAMESPACE FILE` and `trl driver record-keyframe NAMESPACE FILE`: the driver's current
state (its ~/get_state) saved in the goal / keyframe file format (trl_common.state_files, docs/state_files.md).

A robot integrator moves the robot to the goal (or to a key state) by hand or by teleoperation and records it:
record-goal writes FILE with that one entry (a goal file's first entry is the goal); record-keyframe appends an
entry to FILE (made if missing), so the keyframes come in the order they were recorded. Written atomically.
"""
import pathlib

from trl_common.state_files import load_states, save_states


def driver_state(namespace: str, timeout_s: float = 10.0):
    """The TaskState of the driver at `namespace` (its ~/get_state, e.g. /trl/worker0/sim_node)."""
    from trl_common.ros.convert import state_from_msg
    from trl_common.ros.driver_client import DriverClient
    from trl_common.ros.service_link import ServiceLink
    link = ServiceLink('trl_record_state', timeout_s=timeout_s, retry_after_s=min(1.0, timeout_s))
    try:
        return state_from_msg(DriverClient(link, namespace).get_state().state)
    finally:
        link.close()


def record(namespace: str, path, kind: str, name: str = '', timeout_s: float = 10.0) -> str:
    """Save the driver's state to `path` as a goal (kind 'goal': the file's one entry) or a keyframe (kind
    'keyframe': appended). Returns a line saying what was written. ValueError for a file that exists but is no
    state file (it is left as it was)."""
    path = pathlib.Path(path)
    state = driver_state(namespace, timeout_s)
    if kind == 'goal':
        save_states(path, [(name or 'goal', state)], comment=f'goal state recorded from {namespace}/get_state')
        return f'wrote the goal state of {namespace} to {path}'
    named = load_states(path, state, 'keyframe') if path.exists() else []
    named.append((name or f'keyframe{len(named)}', state))
    save_states(path, named, comment=f'keyframes recorded from {namespace}/get_state')
    return f'appended keyframe {len(named) - 1} ({named[-1][0]}) of {namespace} to {path} ({len(named)} in all)'
