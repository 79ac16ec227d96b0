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
The regime of a simulated square-wave cycle, read off its motion (Table 2 by simulation).

By (4.3) the body moves at two velocities only: the undeformed part at nu = x1dot + eps c
while the wave enters (t < delta/c) and nu = x1dot after, the deformed part at nu - eps c.
Per setpoint interval, x1dot is the interval's displacement over its duration (the
simulated cycle is exact between setpoints). Stick-slip: the undeformed part is at rest
all the period (nu = 0, section 4.1); sliding: no part is ever at rest (section 4.2);
'none' otherwise (the blank of Table 2, a mixed motion).
"""

from typing import NamedTuple

import numpy as np
import numpy.typing as npt

REGIMES = ('none', 'stick-slip', 'sliding')     # the codes; 'none' is Table 2's blank
REST = 1e-6         # |velocity| <= REST |eps| c counts as at rest (stamps are whole ns)
SHARE = 1e-3        # 'all' and 'never' of the period, up to this fraction of it


class WaveRegimes(NamedTuple):
    """Per cycle: the regime (a code into REGIMES) and the shares of the period at rest."""

    regime: np.ndarray            # (P,) int8
    rest_undeformed: np.ndarray   # (P,) share of the period with the undeformed part at rest
    rest_deformed: np.ndarray     # (P,) the same for the deformed part


def classify(steps: npt.ArrayLike, stamps_ns: npt.ArrayLike, epsilon: npt.ArrayLike,
             width: npt.ArrayLike, speed: npt.ArrayLike) -> WaveRegimes:
    """
    Classify square-wave cycles from the displacement of x1 over each setpoint interval.

    Args:
        steps: (P, n) displacement [m] of x1 over each of a cycle's n intervals.
        stamps_ns: (P, n + 1) the intervals' ends [ns], from the cycle's start.
        epsilon: (P,) the waves' strain eps.
        width: (P,) their width delta [m].
        speed: (P,) their speed c [m/s].

    Returns:
        WaveRegimes of the P cycles; the shares are of the period's whole nanoseconds.
    """
    steps = np.asarray(steps, dtype=float)
    stamps_ns = np.asarray(stamps_ns, dtype=np.int64)
    epsilon, width, speed = (np.asarray(v, dtype=float)[:, None] for v in (epsilon, width, speed))
    times = stamps_ns / 1e9
    durations_ns = np.diff(stamps_ns, axis=1)
    velocity = steps / np.diff(times, axis=1)
    middle = 0.5 * (times[:, :-1] + times[:, 1:])
    nu = velocity + epsilon * speed * (middle < width / speed)     # (4.3)
    scale = REST * np.abs(epsilon) * speed
    period_ns = stamps_ns[:, -1] - stamps_ns[:, 0]
    rest_undeformed = _share(durations_ns, np.abs(nu) <= scale, period_ns)
    rest_deformed = _share(durations_ns, np.abs(nu - epsilon * speed) <= scale, period_ns)
    regime = np.where(rest_undeformed >= 1.0 - SHARE, REGIMES.index('stick-slip'),
                      np.where(rest_undeformed + rest_deformed <= SHARE,
                               REGIMES.index('sliding'), REGIMES.index('none')))
    return WaveRegimes(regime.astype(np.int8), rest_undeformed, rest_deformed)


def _share(durations_ns, at_rest, period_ns) -> np.ndarray:
    """Return the share of each period spent at rest (whole ns: an exact sum, any order)."""
    return np.where(at_rest, durations_ns, 0).sum(axis=1) / period_ns
