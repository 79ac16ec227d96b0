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

"""Taking a burst straight from a reader, instead of one message per executor wait."""

from typing import Any, Callable

from rclpy.exceptions import InvalidHandle
from rclpy.subscription import Subscription

# At most this many messages taken in one go from one reader: the other readers and the
# timers get their turn at least this often.
DRAIN_BATCH = 500


def drain(subscription: Subscription, handle: Callable[[Any, dict], None],
          limit: int = DRAIN_BATCH) -> int:
    """
    Take what `subscription` holds now and pass each (message, info) to `handle`.

    The executor takes one message per wait; a burst then costs a wait-set round trip
    per message (about 1 ms in rclpy). Called from the subscription's own callback,
    this takes the rest of the burst straight from the reader.

    Args:
        subscription: an rclpy subscription.
        handle: called with (message, info) for each message taken.
        limit: the most to take.

    Returns:
        How many were taken.
    """
    count = 0
    try:
        with subscription.handle:
            while count < limit:
                taken = subscription.handle.take_message(subscription.msg_type,
                                                         subscription.raw)
                if taken is None:
                    break
                handle(*taken)
                count += 1
    except InvalidHandle:
        pass  # destroyed under us: nothing left to take
    return count
