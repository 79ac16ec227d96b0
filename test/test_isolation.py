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
import rclpy
from rclpy.context import Context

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


def test_a_node_of_the_suite_is_seen_only_in_its_own_domain():
    assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    own = int(os.environ['ROS_DOMAIN_ID'])
    other = 102 + (own - 102 + 65) % 130  # in the tests' range, far from ours
    process = subprocess.Popen([SIMULATOR], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        assert 'simulator' in visible_nodes(own, 10.0)
        assert 'simulator' not in visible_nodes(other, 3.0)
    finally:
        process.terminate()
        process.wait(timeout=15)
