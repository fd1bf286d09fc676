"""trl_tools: the `trl` command line and rosbag recording for trl-ros."""
__version__ = '0.1.0'
