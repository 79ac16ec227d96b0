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

"""A stream that should flow and is quiet: for how long."""

import time
from typing import Optional

# A stream that should flow and is quiet this long [s] is reported.
SILENCE = 2.0


def silence(last_at: Optional[float], last_stamp_ns: Optional[int],
            end_ns: Optional[int]) -> float:
    """
    Return the seconds without a message on a stream that should flow, or 0.0.

    Args:
        last_at: the monotonic time of the last message, None before the first.
        last_stamp_ns: its stamp [ns].
        end_ns: the stamp where the stream ends (the gait's end), None if it runs on.

    Returns:
        The quiet time if it is over SILENCE and the stream has not ended, else 0.0.
    """
    if last_at is None or (end_ns is not None and last_stamp_ns is not None
                           and last_stamp_ns >= end_ns):
        return 0.0
    quiet = time.monotonic() - last_at
    return quiet if quiet > SILENCE else 0.0
