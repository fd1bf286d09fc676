"""trl_sim's ROS layer: the sim node, a thin translator between the four driver services and a trl_sim task."""
