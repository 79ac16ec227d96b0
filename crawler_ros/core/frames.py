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
The crawler's frames after REP 105, without ROS: odom -> base_link from x1.

The body moves along the x axis of `odom` only; `base_link` sits at the left end x1
(the paper's x_1, the odometry's pose), never rotated. Frame ids carry an optional
prefix (`r1` gives `r1/odom`), as diff_drive_controller's `tf_frame_prefix` does.
"""

from dataclasses import dataclass
import math
from typing import List, Optional, Tuple

import numpy as np
import numpy.typing as npt

NS = 1_000_000_000
IDENTITY = (0.0, 0.0, 0.0, 1.0)  # quaternion x, y, z, w


@dataclass(frozen=True)
class Transform:
    """One stamped transform, parent -> child, as geometry_msgs/TransformStamped holds it."""

    sec: int
    nanosec: int
    frame_id: str
    child_frame_id: str
    translation: Tuple[float, float, float]
    rotation: Tuple[float, float, float, float]


def frame_problem(value: str, may_be_empty: bool = False) -> Optional[str]:
    """Return why `value` cannot be a tf2 frame id (or prefix), or None if it can."""
    if not value:
        return None if may_be_empty else 'must not be empty'
    if value.startswith('/'):
        return 'must not start with "/" (tf2 frame ids are relative)'
    if any(c.isspace() for c in value) or not value.isprintable():
        return 'must not hold white space or control characters'
    return None


def prefixed(prefix: str, frame: str) -> str:
    """Return `frame` under `prefix`: '' -> frame, 'r1' or 'r1/' -> 'r1/frame'."""
    prefix = prefix.strip('/')
    return f'{prefix}/{frame}' if prefix else frame


def split_stamp(stamp_ns: int) -> Tuple[int, int]:
    """Return (sec, nanosec) of a non-negative stamp in ns, as builtin_interfaces/Time."""
    if stamp_ns < 0:
        raise ValueError(f'stamp {stamp_ns} ns is before time 0')
    return divmod(int(stamp_ns), NS)


def odom_to_base(x1: float, stamp_ns: int, odom_frame: str = 'odom',
                 base_frame: str = 'base_link') -> Transform:
    """Return the transform odom -> base_link at `stamp_ns` for the left end at `x1` [m]."""
    if not math.isfinite(x1):
        raise ValueError(f'x1 = {x1!r} is not finite')
    sec, nanosec = split_stamp(stamp_ns)
    return Transform(sec, nanosec, odom_frame, base_frame, (float(x1), 0.0, 0.0), IDENTITY)


def odom_to_base_series(x1: npt.ArrayLike, stamps_ns: npt.ArrayLike, odom_frame: str = 'odom',
                        base_frame: str = 'base_link') -> List[Transform]:
    """Return odom_to_base for each (x1, stamp) of two equally long sequences."""
    x1 = np.asarray(x1, dtype=float)
    stamps = np.asarray(stamps_ns, dtype=np.int64)
    if x1.shape != stamps.shape or x1.ndim != 1:
        raise ValueError(f'{x1.shape} positions for {stamps.shape} stamps')
    return [odom_to_base(float(x), int(t), odom_frame, base_frame)
            for x, t in zip(x1, stamps)]
