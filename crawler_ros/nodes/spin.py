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

"""
How every crawler node runs: its main, its executor, its stop on SIGINT or SIGTERM.

`spin_node(NodeClass)` is every node's `main`: the Fast DDS profile, rclpy without its
signal handlers, the node spun until a stop is asked, then wound down (what it published
acknowledged, its readers drained) and shut down. A node that cannot start raises
SystemExit with one line: printed, exit 2.
"""

from dataclasses import dataclass
import os
import signal
import time
from typing import Any, Optional

from crawler_ros import dds
from crawler_ros.nodes.collector import freeze_start_up
from crawler_ros.nodes.liveness import withdraw_heartbeat
import rclpy
from rclpy.duration import Duration
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions


@dataclass(frozen=True)
class SpinSettings:
    """
    How a node's executor runs.

    Attributes:
        batch_pause: seconds to sleep between executor wake-ups, so messages gather and
            one wake-up takes a batch (drain); 0 for a node that must answer at once.
        events_executor: the node is on the real-time path: CRAWLER_EXECUTOR=events puts
            it on rclpy's EventsExecutor (make_executor).
    """

    batch_pause: float = 0.0
    events_executor: bool = False


class StopRequest:
    """
    SIGINT and SIGTERM set a flag; the spin loop then ends and the node winds down.

    rclpy's own handlers shut the context down at once, which drops what is still queued
    or unacknowledged (the recorder's readers, the last progress of a run); ours let the
    node finish: wait for its reliable messages to be acknowledged, drain, close.
    """

    def __init__(self):
        """Take SIGINT and SIGTERM from rclpy (started without its handlers)."""
        self.requested = False
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._request)

    def _request(self, signum, frame):
        self.requested = True


def make_executor(node: Node, settings: SpinSettings) -> Executor:
    """
    Return the node's executor: the SingleThreadedExecutor, or an experiment's.

    CRAWLER_EXECUTOR=events (an experiment, off by default) puts the real-time path (the
    gait generator and the simulator in real time: `events_executor`) on rclpy's
    EventsExecutor (rclpy.experimental, C++): a message or a timer without a wait set
    rebuilt, about 30 % less CPU and half the wake-up delay at 1 kHz. It is not the
    default: under it test_faults failed 3 of 5 (peers killed not reported gone by the
    simulator and the gait generator; docs/benchmarks.md).
    """
    if settings.events_executor and os.environ.get('CRAWLER_EXECUTOR') == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=node.context)
    return SingleThreadedExecutor(context=node.context)


def spin_until_stopped(node: Node, stop: StopRequest,
                       settings: SpinSettings = SpinSettings()) -> None:
    """
    Spin until a stop is requested or the context ends, then wind the node down.

    Args:
        node: the node (with `wind_down(executor)`).
        stop: what says to stop.
        settings: how its executor runs.
    """
    executor = make_executor(node, settings)
    executor.add_node(node)
    freeze_start_up()
    try:
        while not stop.requested and node.context.ok():
            executor.spin_once(timeout_sec=0.1)
            if settings.batch_pause:
                time.sleep(settings.batch_pause)
        withdraw_heartbeat(node)
        node.wind_down(executor)
    finally:
        executor.remove_node(node)
        executor.shutdown()


class GracefulNode:
    """Mixin: how the node spins, and after a stop a bounded wait for its readers' acks."""

    ACK_TIMEOUT = Duration(seconds=8.0)  # a lagging recorder must get the tail of a fast run
    spin_settings = SpinSettings()

    def wind_down(self, executor: Executor) -> None:
        """Wait (bounded) until the reliable readers have what we published."""
        for publisher in self.publishers:
            if publisher.qos_profile.reliability == ReliabilityPolicy.RELIABLE:
                if not publisher.wait_for_all_acked(self.ACK_TIMEOUT):
                    # a reader still waits for repairs that this exit takes with it
                    print(f'[WARN] [{self.get_name()}]: {publisher.topic_name}: not every '
                          f'sample acknowledged after {self.ACK_TIMEOUT.nanoseconds / 1e9} s; '
                          'a reader may miss the last ones', flush=True)

    def shutdown(self) -> None:
        """Release what the node holds before it is destroyed (nothing by default)."""


def spin_node(node_class: type, args: Optional[list] = None, **kwargs: Any) -> int:
    """
    Run a node until SIGINT or SIGTERM: every node's `main`.

    Args:
        node_class: the node.
        args: the command line (`--ros-args ...`).
        **kwargs: what the node is made with.

    Returns:
        0 after a stop; 2 if the node could not start (one line said why).
    """
    dds.use_profile()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = StopRequest()
    node = None
    try:
        node = node_class(**kwargs)
        spin_until_stopped(node, stop, node.spin_settings)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except SystemExit as error:
        # a node that cannot start (bad parameters, an unusable bag) or refuses to (a
        # second /clock source) raises SystemExit with one line: said, exit 2
        if isinstance(error.code, str):
            print(error.code, flush=True)
            return 2
        raise
    finally:
        if node is not None:
            node.shutdown()
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
