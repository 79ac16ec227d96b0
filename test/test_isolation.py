# Copyright 2026 crawler_ros maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""DDS stays on this machine and in this test run's own domain."""

import os
import subprocess
import time

from ament_index_python.packages import get_package_prefix
from crawler_ros.harness import DOMAINS, SHELL_DOMAINS
import rclpy
from rclpy.context import Context

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SIMULATOR = os.path.join(get_package_prefix('crawler_ros'), 'lib', 'crawler_ros', 'simulator')


def visible_nodes(domain: int, seconds: float) -> set:
    context = Context()
    rclpy.init(context=context, domain_id=domain)
    node = rclpy.create_node('isolation_probe', context=context)
    try:
        names, deadline = set(), time.monotonic() + seconds
        while time.monotonic() < deadline and 'simulator' not in names:
            time.sleep(0.2)
            names = set(node.get_node_names())
        return names
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def test_a_node_of_the_suite_is_seen_only_in_its_own_domain(another_domain):
    assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    own = int(os.environ['ROS_DOMAIN_ID'])
    other = another_domain          # claimed: no other run is in it while we look
    assert own in DOMAINS and other in DOMAINS and other != own
    process = subprocess.Popen([SIMULATOR], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        assert 'simulator' in visible_nodes(own, 10.0)
        assert 'simulator' not in visible_nodes(other, 3.0)
    finally:
        process.terminate()
        process.wait(timeout=15)


def test_test_domains_keep_clear_of_the_ephemeral_ports():
    # Fast DDS's RTPS ports for domain d, participant i: 7400 + 250 d + {0, 1} (multicast),
    # + 10 + 2 i and + 11 + 2 i (unicast). A port of Linux's ephemeral range may be taken by
    # any program's outgoing socket: the tests' domains stay below it for ids up to 53.
    with open('/proc/sys/net/ipv4/ip_local_port_range') as stream:
        ephemeral = int(stream.read().split()[0])
    assert max(DOMAINS) <= 101 and 7400 + 250 * max(DOMAINS) + 11 + 2 * 53 < ephemeral
    assert set(DOMAINS).isdisjoint(SHELL_DOMAINS) and 0 not in DOMAINS


def test_a_shell_takes_a_domain_of_its_own():
    """env.sh picks 1..49 where none is set: never a test run's (docs/testing.md, Domains)."""
    env = {k: v for k, v in os.environ.items() if k != 'ROS_DOMAIN_ID'}
    picked = set()
    for _ in range(4):
        result = subprocess.run(['sh', '-c', '. ./env.sh && echo "$ROS_DOMAIN_ID"'], cwd=REPO,
                                env=env, capture_output=True, text=True, timeout=60)
        assert result.returncode == 0, result.stderr
        picked.add(int(result.stdout.split()[-1]))
    assert picked <= set(SHELL_DOMAINS), picked
