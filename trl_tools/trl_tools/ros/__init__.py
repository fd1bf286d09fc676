"""trl_tools' ROS layer: the bag recorder node."""
