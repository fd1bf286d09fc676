"""The ROS layer every trl-ros node shares: node lifecycle and parameters (node_runtime), message conversion
(convert). Only modules under a package's ros/ may import rclpy or trl_msgs."""
