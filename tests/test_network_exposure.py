"""DDS network exposure: with the env.sh defaults a node's sockets are all on 127.0.0.1 (docs/network.md).

The sockets are read from the node's own process: /proc/<pid>/fd names each socket's inode, and
/proc/<pid>/net/{udp,udp6,tcp,tcp6} gives the local address bound for that inode. Unix and netlink sockets
(shared memory transport, interface listing) are not network exposure and are left out.
"""
import ipaddress
import os
import subprocess
import time

import pytest
from trl_msgs.msg import TaskState
from trl_msgs.srv import GetState, SetState

from helpers.ros_proc import REPO, call_service, ros_client, start_process, stop_process

pytestmark = pytest.mark.ros

ENV_SH = REPO / 'env.sh'
PROFILE = REPO / 'trl_tools' / 'config' / 'fastdds_loopback.xml'
SERVER = REPO / 'tests' / 'helpers' / 'task_state_server.py'
# What env.sh decides; the test's own values must not leak into the children.
NETWORK_VARS = ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE', 'ROS_AUTOMATIC_DISCOVERY_RANGE',
                'ROS_LOCALHOST_ONLY', 'ROS_STATIC_PEERS', 'TRL_NETWORK')


def env_sh_env(**extra):
    """This process's environment (ROS_DOMAIN_ID from conftest kept) minus the network settings, plus extra."""
    if not ENV_SH.exists():
        pytest.fail(f'{ENV_SH} is missing: run scripts/setup.sh (./trl test does)')
    env = {k: v for k, v in os.environ.items() if k not in NETWORK_VARS}
    env.update(extra)
    return env


def start_with_env_sh(args, log_path, **extra):
    """Run args after `. env.sh`, exec'd so that the returned process is the node itself."""
    return start_process(['bash', '-c', '. "$0" && exec "$@"', str(ENV_SH), *args], log_path, env_sh_env(**extra))


def inet_sockets(pid):
    """(protocol, address, port) of every TCP/UDP socket the process owns."""
    inodes = set()
    for fd in os.listdir(f'/proc/{pid}/fd'):
        try:
            target = os.readlink(f'/proc/{pid}/fd/{fd}')
        except OSError:  # closed meanwhile
            continue
        if target.startswith('socket:['):
            inodes.add(target[len('socket:['):-1])
    found = []
    for proto in ('udp', 'udp6', 'tcp', 'tcp6'):
        with open(f'/proc/{pid}/net/{proto}') as table:
            next(table)
            for line in table:
                fields = line.split()
                if fields[9] not in inodes:
                    continue
                hex_addr, hex_port = fields[1].split(':')
                raw = bytes.fromhex(hex_addr)
                # The kernel prints the address as 32-bit words in host (little-endian) order.
                raw = b''.join(raw[i:i + 4][::-1] for i in range(0, len(raw), 4))
                found.append((proto, ipaddress.ip_address(raw), int(hex_port, 16)))
    return found


def wait_for_server(node, client, proc, log_path, timeout=20.0):
    deadline = time.monotonic() + timeout
    while not client.wait_for_service(timeout_sec=0.5):
        assert proc.poll() is None, f'server exited:\n{log_path.read_text()}'
        assert time.monotonic() < deadline, f'server never appeared:\n{log_path.read_text()}'


def test_env_sh_sets_the_loopback_profile_only_as_a_default(tmp_path):
    show = 'echo "$FASTRTPS_DEFAULT_PROFILES_FILE|$FASTDDS_DEFAULT_PROFILES_FILE|$ROS_AUTOMATIC_DISCOVERY_RANGE"'

    def source(**extra):
        out = subprocess.run(['bash', '-c', f'. "$0" >/dev/null && {show}', str(ENV_SH)], env=env_sh_env(**extra),
                             capture_output=True, text=True, timeout=60, check=True)
        return out.stdout.strip().split('|')

    assert source() == [str(PROFILE), str(PROFILE), 'SYSTEM_DEFAULT']
    assert source(TRL_NETWORK='multi-host') == ['', '', 'SUBNET']
    own = str(tmp_path / 'mine.xml')
    assert source(FASTRTPS_DEFAULT_PROFILES_FILE=own) == [own, own, 'LOCALHOST']
    # The installed copy (share/trl_tools/config, setup.py data_files) is the same file, for a full Jazzy install.
    from ament_index_python.packages import get_package_share_directory
    installed = os.path.join(get_package_share_directory('trl_tools'), 'config', PROFILE.name)
    with open(installed, 'rb') as f:
        assert f.read() == PROFILE.read_bytes()


def test_node_listens_on_loopback_only_and_still_answers_across_processes(tmp_path):
    log = tmp_path / 'server.log'
    server = start_with_env_sh(['python', str(SERVER)], log)
    try:
        with ros_client('exposure_client') as (node, executor):
            set_client = node.create_client(SetState, '/trl_test/task_state_server/set_state')
            get_client = node.create_client(GetState, '/trl_test/task_state_server/get_state')
            wait_for_server(node, set_client, server, log)
            assert get_client.wait_for_service(timeout_sec=10.0)

            # Two processes, both on the profile, still talk: a state set by one is read back.
            state = TaskState()
            state.joints.name, state.joints.position = ['shoulder_pan_joint'], [0.5]
            try:  # the first reply after discovery can be lost (ros2/rmw#372): one resend, as the learner would
                reply = call_service(node, executor, set_client, SetState.Request(state=state))
            except TimeoutError:
                reply = call_service(node, executor, set_client, SetState.Request(state=state))
            assert reply.success
            got = call_service(node, executor, get_client, GetState.Request())
            assert got.success and list(got.state.joints.position) == [0.5]

            sockets = inet_sockets(server.pid)
            assert any(proto == 'udp' for proto, _, _ in sockets), f'no UDP socket found to check: {sockets}'
            exposed = [s for s in sockets if not s[1].is_loopback]
            assert not exposed, f'DDS sockets bound beyond loopback with the env.sh defaults: {exposed}'
    finally:
        assert stop_process(server) == 0, log.read_text()


def test_without_the_profile_the_node_binds_all_interfaces(tmp_path):
    # The multi-host switch: the same node, the same client, only the profile left out. This is what shows that
    # the profile, not the discovery range or the test's setup, keeps the sockets on loopback.
    log = tmp_path / 'server.log'
    server = start_with_env_sh(['python', str(SERVER)], log, TRL_NETWORK='multi-host')
    try:
        with ros_client('exposure_client') as (node, _):
            client = node.create_client(GetState, '/trl_test/task_state_server/get_state')
            wait_for_server(node, client, server, log)
            sockets = inet_sockets(server.pid)
            wildcard = [s for s in sockets if s[1].is_unspecified]
            assert wildcard, f'expected a socket on 0.0.0.0 without the profile, got {sockets}'
    finally:
        assert stop_process(server) == 0, log.read_text()
