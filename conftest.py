"""Test-wide settings, for every test under this repository (tests/ and each package's test/).

Tests that start ROS nodes must never hear another test run on the same machine: each pytest process gets
its own ROS_DOMAIN_ID and LOCALHOST discovery, before anything imports rclpy, and child processes inherit them.
"""
import os

# Domain ids 1..100 are safe with Fast DDS's default port mapping; pick one from the pid unless the caller
# set TRL_TEST_DOMAIN_ID on purpose.
os.environ['ROS_DOMAIN_ID'] = os.environ.get('TRL_TEST_DOMAIN_ID', str(1 + os.getpid() % 100))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('MUJOCO_GL', 'egl')
