"""No DDS socket leaves loopback while our nodes run (read with `ss`)."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import time
from collections.abc import Callable
from typing import Any

import pytest

pytestmark = pytest.mark.skipif(shutil.which('ss') is None, reason='iproute2 ss not installed')


def sockets_of(pid: int) -> list[str]:
    """Local addresses of every UDP/TCP socket the process holds."""
    out = subprocess.run(['ss', '-tuanp'], capture_output=True, text=True, check=True).stdout
    addresses = []
    for line in out.splitlines():
        if f'pid={pid},' in line:
            fields = line.split()
            addresses.append(fields[4])
    return addresses


def non_loopback(addresses: list[str]) -> list[str]:
    bad = []
    for address in addresses:
        host = address.rsplit(':', 1)[0].strip('[]')
        host = re.sub(r'%.*$', '', host)
        if not (host.startswith('127.') or host in {'::1', '::ffff:127.0.0.1'}):
            bad.append(address)
    return bad


def test_in_process_node_binds_loopback_only(ros_context: Any, spin: Any) -> None:
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from std_msgs.msg import Float64

    node = Node('loopback_probe', context=ros_context, start_parameter_services=False)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    got: list[Float64] = []
    pub = node.create_publisher(Float64, 'probe', 10)
    node.create_subscription(Float64, 'probe', got.append, 10)
    try:
        assert spin(executor, lambda: pub.get_subscription_count() > 0, 10.0)
        pub.publish(Float64(data=1.0))
        assert spin(executor, lambda: bool(got), 10.0)
        addresses = sockets_of(os.getpid())
        assert addresses, 'no sockets seen: the check would be vacuous'
        assert non_loopback(addresses) == []
    finally:
        executor.shutdown()
        node.destroy_node()


def test_controller_process_binds_loopback_only(
        ros_subprocess_env: Callable[[int], dict[str, str]]) -> None:
    from ament_index_python.packages import get_package_prefix

    exe = os.path.join(get_package_prefix('boom_roll_controller'), 'lib', 'boom_roll_controller',
                       'controller')
    proc = subprocess.Popen([exe], env=ros_subprocess_env(2), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 30
        addresses: list[str] = []
        # The wheels re-exec python once, keeping the pid; wait until DDS opened its sockets.
        while time.monotonic() < deadline and len(addresses) < 2:
            assert proc.poll() is None, 'controller exited early'
            addresses = sockets_of(proc.pid)
            time.sleep(0.2)
        assert len(addresses) >= 2, 'controller opened no DDS sockets within 30 s'
        assert non_loopback(addresses) == []
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def test_address_check_flags_a_lan_address() -> None:
    assert non_loopback(['127.0.0.1:7410', '[::1]:80']) == []
    assert non_loopback(['192.168.1.5:7400', '0.0.0.0:7400', '*:7400']) == [
        '192.168.1.5:7400', '0.0.0.0:7400', '*:7400']
