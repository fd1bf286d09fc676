"""trl_common: what the simulator, the learner and a robot driver share.

Core (no rclpy, no trl_msgs): task_types (TaskState, Step, the specs), state_files (the YAML state format),
reply_cache. The ROS layer every node uses lives in trl_common.ros (node lifecycle, message conversion).
"""
__version__ = '0.1.0'
