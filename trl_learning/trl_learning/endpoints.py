"""Where an A3C worker finds the other nodes, and how long it waits for them (no rclpy)."""
import dataclasses


@dataclasses.dataclass
class Endpoints:
    """Where a worker finds the other nodes (fully qualified service prefixes)."""

    sim_node_format: str = '/trl/worker{worker}/sim_node'
    curriculum: str = '/trl/curriculum_node'   # '' = no curriculum: every episode starts at the task start
    tendency: str = '/trl/tendency_node'       # '' = no tendency hints, no submitted episodes
    submit_episodes: bool = True               # hand labelled episodes to the tendency node (variant trl)
    # a call with no answer to any attempt in this time: its node is gone, the error names it
    timeout_s: float = 30.0
    # an attempt without a reply after this long is sent again (same request_id); each further wait doubles, up to
    # timeout_s in all
    retry_after_s: float = 1.0
    sample_retry_s: float = 0.05               # wait between SampleStart calls while there is no start
