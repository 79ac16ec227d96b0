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

"""A /crawler/gait message as a node takes it: the description, or a warning and nothing."""

from typing import Optional

from crawler_ros.core.contract import ContractError, GaitDescription
from rclpy.node import Node
from std_msgs.msg import String


def received_gait(node: Node, msg: String) -> Optional[GaitDescription]:
    """
    Return the gait description a /crawler/gait message carries.

    Args:
        node: the node that received it (a malformed one is warned of in its log).
        msg: the message.

    Returns:
        The description, or None for a malformed one (ignored: the gait in force stays).
    """
    try:
        return GaitDescription.from_json(msg.data)
    except ContractError as error:
        node.get_logger().warn(f'ignoring malformed /crawler/gait: {error}')
        return None
