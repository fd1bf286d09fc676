"""recorder: records chosen topics to a rosbag2 folder with rosbags (no rosbag2 install needed).

    ros2 run trl_tools recorder --ros-args -p topics:="['/sim/sim_node/image_raw']" -p output:=runs/bag

Messages are taken raw (CDR bytes, as published) and stamped with the receive time. A topic is subscribed as
soon as a publisher of it appears in the ROS graph, with the type the graph names and a QoS that publisher can
serve (best effort if it offers best effort, transient local if it latches: trl_tools.bag_qos); the publishers'
own profiles are written to the bag's offered_qos_profiles, so playback offers them again. A publisher that
appears later with another profile is not adapted to. Ctrl-C or SIGTERM closes the bag, which is
then finalised and readable by rosbags and `ros2 bag`. Every FLUSH_S the bag is flushed (storage committed,
metadata.yaml rewritten), so a recorder killed with SIGKILL loses at most the last FLUSH_S of messages: a sqlite3
bag reads as it is, an mcap one after `trl bag reindex BAG`.
"""
import importlib
import sys

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from trl_common.ros.node_runtime import run_node
from trl_tools import bag_qos
from trl_tools.bags import STORAGES, BagWriter

FLUSH_S = 1.0  # what a kill may lose; a flush costs a commit (with fsync) and a metadata.yaml rewrite


def _profile(qos) -> dict:
    """An rclpy QoSProfile (a publisher's, from the graph) as trl_tools.bag_qos takes it."""
    return {'history': int(qos.history), 'depth': int(qos.depth), 'reliability': int(qos.reliability),
            'durability': int(qos.durability), 'liveliness': int(qos.liveliness),
            'deadline_ns': qos.deadline.nanoseconds, 'lifespan_ns': qos.lifespan.nanoseconds,
            'lease_ns': qos.liveliness_lease_duration.nanoseconds,
            'avoid_ros_namespace_conventions': bool(qos.avoid_ros_namespace_conventions)}


def get_message(ros_type: str):
    """'sensor_msgs/msg/Image' -> the sensor_msgs.msg.Image class."""
    pkg, kind, name = ros_type.split('/')
    return getattr(importlib.import_module(f'{pkg}.{kind}'), name)


class Recorder(Node):
    def __init__(self):
        super().__init__('recorder')
        p = self.declare_parameter

        def desc(text):  # read-only: read once, at start; `ros2 param set` is refused, not silently ignored
            return ParameterDescriptor(description=text, read_only=True)
        self.topics = list(p('topics', [''], desc('topics to record (absolute names)')).value)
        output = p('output', '', desc('bag folder to create (must not exist)')).value
        storage = p('storage', 'sqlite3', desc(f'one of {sorted(STORAGES)}')).value
        self.topics = [t for t in self.topics if t]
        if not self.topics:
            raise ValueError('parameter topics: give at least one topic to record')
        bad = [t for t in self.topics if not t.startswith('/')]
        if bad:
            raise ValueError(f'parameter topics: names must be absolute, got {bad}')
        if not output:
            raise ValueError('parameter output: give the bag folder to create')
        if storage not in STORAGES:
            raise ValueError(f'parameter storage = {storage!r}: one of {sorted(STORAGES)}')
        self.bag = BagWriter(output, storage)
        self.subscribed = set()
        self.create_timer(0.2, self._discover)
        self.create_timer(FLUSH_S, self.bag.flush)
        self._discover()

    def _discover(self):
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        graph = dict(self.get_topic_names_and_types())
        for topic in self.topics:
            if topic in self.subscribed or topic not in graph:
                continue
            offered = [_profile(info.qos_profile) for info in self.get_publishers_info_by_topic(topic)]
            if not offered:
                continue  # only subscribers so far: wait for a publisher, whose QoS decides ours
            ros_type = graph[topic][0]           # 'sensor_msgs/msg/Image'
            self.bag.add_topic(topic, ros_type, bag_qos.bag_profiles(offered))
            policies = bag_qos.subscription_policies(offered)
            qos = QoSProfile(depth=100, reliability=ReliabilityPolicy(policies['reliability']),
                             durability=DurabilityPolicy(policies['durability']))
            self.create_subscription(get_message(ros_type), topic, self._writer_for(topic), qos, raw=True)
            self.subscribed.add(topic)
            self.get_logger().info(f'recording {topic} [{ros_type}] ({qos.reliability.name.lower()}, '
                                   f'{qos.durability.name.lower()})')

    def _writer_for(self, topic):
        def write(raw: bytes):
            self.bag.write(topic, self.get_clock().now().nanoseconds, raw)
        return write

    def close(self):
        self.bag.close()
        counts = ', '.join(f'{t}: {n}' for t, n in self.bag.counts.items()) or 'nothing'
        print(f'recorder: wrote {self.bag.path} ({counts})', file=sys.stderr)


def main(args=None):
    usage = ('usage: recorder --ros-args -p topics:="[\'/a\', \'/b\']" -p output:=BAG [-p storage:=sqlite3|mcap]\n'
             + __doc__.split('\n\n')[1])
    return run_node('recorder', Recorder, usage, args, refusals=(ValueError, FileExistsError), on_close=Recorder.close)


if __name__ == '__main__':
    sys.exit(main())
