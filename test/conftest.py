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

"""Let the tests see the installed crawler_ros, never the source tree; the `ros` fixture."""

import os
import sys
import time

import pytest

# `python -m pytest` from the repo root puts the root first on sys.path, where the source
# package would shadow the colcon install that the tests are meant to exercise.
_SOURCE_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != _SOURCE_ROOT]
# the tests' shared oracles (test/oracles.py), importable as `oracles`
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

# One DDS domain per test run, kept on loopback, so parallel runs never cross-talk. Shells
# from env.sh take domains 1..49; test runs take one of 50..101 (harness.DOMAINS), claimed
# with a lock file held for the whole run, so two runs on this machine never share one.
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'


def _use_profile():
    # the shipped Fast DDS profile (config/fastdds.xml), before our first participant
    from crawler_ros import dds
    dds.use_profile()


_use_profile()


def _claim_domain():
    from crawler_ros.harness import claim_domain
    claimed = claim_domain(os.getpid())
    if claimed is None:
        raise RuntimeError('no free ROS domain in 50..101 for this test run')
    return claimed


_DOMAIN, _DOMAIN_LOCK = _claim_domain()
os.environ['ROS_DOMAIN_ID'] = str(_DOMAIN)


@pytest.fixture
def another_domain():
    """Claim a second domain of harness.DOMAINS for one test (its lock held meanwhile)."""
    from crawler_ros.harness import claim_domain
    claimed = claim_domain(os.getpid() + 26, avoid={_DOMAIN})
    if claimed is None:
        raise RuntimeError('no second free ROS domain in 50..101 for this test')
    domain, lock = claimed
    try:
        yield domain
    finally:
        lock.close()


@pytest.fixture
def ros():
    """
    Nodes in-process: a fresh rclpy context and executor; (context, add, spin_until).

    `add(node)` spins the node with the others; `spin_until(condition, timeout)` spins until
    `condition()` holds or the timeout [s] ends, and returns `condition()`.
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    context = rclpy.context.Context()
    rclpy.init(context=context)
    executor = SingleThreadedExecutor(context=context)
    nodes = []

    def add(node):
        nodes.append(node)
        executor.add_node(node)
        return node

    def spin_until(condition, timeout=10.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and not condition():
            executor.spin_once(timeout_sec=0.02)
        return condition()

    yield context, add, spin_until
    for node in nodes:
        node.destroy_node()
    executor.shutdown()
    rclpy.try_shutdown(context=context)
