"""The QoS a recorder writes into a bag and subscribes with (no rclpy): as rosbag2 does, each topic's
`offered_qos_profiles` are its publishers' own profiles (so `ros2 bag play` offers them again: phase_status stays
latched, images stay best effort), and the recorder subscribes with a profile every publisher can serve.

A profile here is a dict of the rmw values: history, depth, reliability, durability, liveliness (the integer
policy values rclpy's enums carry, which are rosbags' too) and deadline_ns, lifespan_ns, lease_ns (durations in
nanoseconds), plus avoid_ros_namespace_conventions.
"""
from typing import Dict, List, Sequence

from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

RELIABLE, BEST_EFFORT = QosReliability.RELIABLE.value, QosReliability.BEST_EFFORT.value
TRANSIENT_LOCAL, VOLATILE = QosDurability.TRANSIENT_LOCAL.value, QosDurability.VOLATILE.value


def _time(ns: int) -> QosTime:
    sec, nsec = divmod(int(ns), 1_000_000_000)
    return QosTime(sec=sec, nsec=nsec)


def bag_qos(profile: Dict[str, int]) -> Qos:
    """One publisher's profile as rosbags writes it into metadata.yaml (offered_qos_profiles)."""
    return Qos(history=QosHistory(profile['history']), depth=int(profile['depth']),
               reliability=QosReliability(profile['reliability']), durability=QosDurability(profile['durability']),
               deadline=_time(profile['deadline_ns']), lifespan=_time(profile['lifespan_ns']),
               liveliness=QosLiveliness(profile['liveliness']),
               liveliness_lease_duration=_time(profile['lease_ns']),
               avoid_ros_namespace_conventions=bool(profile.get('avoid_ros_namespace_conventions', False)))


def subscription_policies(offered: Sequence[Dict[str, int]]) -> Dict[str, int]:
    """Reliability and durability a subscription needs to hear every publisher in `offered` (rosbag2's rule):
    reliable only if all offer reliable, transient local only if all offer it (then the latched message of
    each is recorded too). An empty `offered` is an error: there is nothing to adapt to."""
    if not offered:
        raise ValueError('no publisher: nothing to adapt the subscription to')
    return {'reliability': RELIABLE if all(p['reliability'] == RELIABLE for p in offered) else BEST_EFFORT,
            'durability': TRANSIENT_LOCAL if all(p['durability'] == TRANSIENT_LOCAL for p in offered)
            else VOLATILE}


def bag_profiles(offered: Sequence[Dict[str, int]]) -> List[Qos]:
    return [bag_qos(p) for p in offered]
