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
DiagnosticStatus and DiagnosticArray from a record's pairs, or a node's health values.

Records (core.contract) give their values as (key, string) pairs; a node's health on
/diagnostics is a dict, written as decimal strings (repr precision). One status per node
every second, named `<node's full name>: <what>` (docs/interfaces.md, "Diagnostics").
"""

from typing import Iterable, Union

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR


def status(name: str, level: bytes, message: str, values: Union[dict, Iterable[tuple]],
           hardware_id: str = '') -> DiagnosticStatus:
    """
    Make a DiagnosticStatus.

    Args:
        name: the status's name.
        level: OK, WARN or ERROR.
        message: its message.
        values: a record's (key, string) pairs (core.contract's `to_pairs`), or a dict of
            health values, written as decimal strings (repr precision).
        hardware_id: what it is about ('' for nothing in particular).

    Returns:
        The status.
    """
    pairs = values.items() if isinstance(values, dict) else values
    return DiagnosticStatus(
        level=level, name=name, message=message, hardware_id=hardware_id,
        values=[KeyValue(key=k, value=v if isinstance(v, str) else repr(v)) for k, v in pairs])


def diagnostic_array(stamp: Time, statuses: Iterable[DiagnosticStatus]) -> DiagnosticArray:
    """Return a DiagnosticArray of `statuses` stamped `stamp` (builtin_interfaces/Time)."""
    msg = DiagnosticArray()
    msg.header.stamp = stamp
    msg.status = list(statuses)
    return msg


class Health:
    """A node's one status on /diagnostics: `<full name>: <what>`, stamped with its clock."""

    def __init__(self, node: Node, what: str):
        """Publish `node`'s health on /diagnostics as `<its full name>: <what>`."""
        self.node = node
        self.name = f'{node.get_fully_qualified_name()}: {what}'
        self.publisher = node.create_publisher(DiagnosticArray, '/diagnostics', 10)

    def publish(self, level: bytes, message: str, values: dict, hardware_id: str = '') -> None:
        """Publish the node's health now."""
        self.publisher.publish(diagnostic_array(
            self.node.get_clock().now().to_msg(),
            [status(self.name, level, message, values, hardware_id)]))
