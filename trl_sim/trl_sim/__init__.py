"""trl_sim: the tasks of the Tendency RL paper and the sim node that serves them over ROS 2.

The pure core (no rclpy) lives in this package's modules; `sim_node` only translates messages.
"""
__version__ = '0.1.0'
