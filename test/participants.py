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
A second DDS participant in a test process, as a peer in a process of its own has.

Within one participant Fast DDS asserts no automatic liveliness to local readers: a peer
whose heartbeat stops there loses its lease at its deadline. In a participant of its own
its lease holds for as long as the participant lives, as between the product's processes.
"""

import contextlib
from typing import Iterator, Optional, Tuple

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor


@contextlib.contextmanager
def own_participant(domain_id: Optional[int] = None
                    ) -> Iterator[Tuple[Context, SingleThreadedExecutor]]:
    """Yield a context of its own (a participant) and an executor on it; shut both down after."""
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    executor = SingleThreadedExecutor(context=context)
    try:
        yield context, executor
    finally:
        executor.shutdown()
        rclpy.try_shutdown(context=context)


class SpunInTurn:
    """Executors spun one after the other, each for its share of the timeout."""

    def __init__(self, *executors):
        self.executors = executors

    def spin_once(self, timeout_sec: float) -> None:
        for executor in self.executors:
            executor.spin_once(timeout_sec=timeout_sec / len(self.executors))
