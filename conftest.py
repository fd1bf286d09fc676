"""Test-wide settings, for every test under this repository (tests/ and each package's test/).

Tests that start ROS nodes must never hear another test run on the same machine: each pytest process gets
its own ROS_DOMAIN_ID and local-only discovery, before anything imports rclpy, and child processes inherit them.
"""
import os

# Domain ids 1..100 are safe with Fast DDS's default port mapping; pick one from the pid unless the caller
# set TRL_TEST_DOMAIN_ID on purpose.
os.environ['ROS_DOMAIN_ID'] = os.environ.get('TRL_TEST_DOMAIN_ID', str(1 + os.getpid() % 100))
# Loopback-only DDS sockets, the default env.sh sets too (docs/network.md); TRL_NETWORK=multi-host leaves it out.
# With that profile discovery is the profile's (SYSTEM_DEFAULT, unicast to 127.0.0.1): LOCALHOST would make
# rmw_fastrtps add a UDP transport of its own bound to all interfaces.
_profile = os.path.join(os.path.dirname(os.path.realpath(__file__)), 'trl_tools', 'config', 'fastdds_loopback.xml')
if os.environ.get('TRL_NETWORK') != 'multi-host':
    os.environ.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE', _profile)
    os.environ.setdefault('FASTDDS_DEFAULT_PROFILES_FILE', os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'])
_loopback = os.path.realpath(os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE', '')) == _profile
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SYSTEM_DEFAULT' if _loopback else 'LOCALHOST'
os.environ.setdefault('MUJOCO_GL', 'egl')
