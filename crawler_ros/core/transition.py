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
The path between two strokes: from the shape one leaves to the shape the next starts in.

A stroke change applies at a cycle boundary, where the running stroke is in its first
shape. Where the new stroke starts from another shape, the gait generator first runs a
transition (no ROS here): every length moves straight, at one constant rate, from the
old shape to the new one, on the setpoint grid of gait.rate, in the shortest whole
number of nanoseconds that keeps every rate at or below commands.max_rate times
(1 - RATE_MARGIN) (the stamps are whole nanoseconds, each setpoint on the line at its own
stamp: the secants stay under the limit), at least one setpoint interval 1/gait.rate.
Its lengths lie between two shapes that each passed commands.min_length and max_length,
so inside them; its force is checked against commands.max_force (core.hardware).
"""

from dataclasses import dataclass
import math
from typing import Optional, Tuple

import numpy as np

from . import hardware
from .friction import Friction
from .schedule import NS

# Below max_rate by this fraction: the secants between whole-nanosecond stamps stay under it.
RATE_MARGIN = 1e-6


@dataclass(frozen=True)
class Transition:
    """
    One straight path of setpoints, a schedule that does not repeat.

    Setpoint k < samples is stamped start + offsets_ns[k] and carries lengths[k] and
    rates[k]; setpoint `samples`, stamped start + period_ns, is the next stroke's first
    (`end`, `end_rates`): what `sample` gives for any index from `samples` on.
    """

    period_ns: int
    offsets_ns: tuple
    lengths: np.ndarray
    rates: np.ndarray
    end: np.ndarray
    end_rates: np.ndarray

    @property
    def samples(self) -> int:
        """Return the setpoints of the transition, its end excluded."""
        return len(self.offsets_ns)

    def stamp_ns(self, index: int, start_ns: int = 0) -> int:
        """Return the stamp of setpoint `index` (`samples`: the end) [ns]."""
        if index >= self.samples:
            return start_ns + self.period_ns
        return start_ns + self.offsets_ns[index]

    def sample(self, index: int) -> Tuple[np.ndarray, np.ndarray]:
        """Return the lengths and rates of setpoint `index` (from `samples` on: the end)."""
        if index >= self.samples:
            return self.end, self.end_rates
        return self.lengths[index], self.rates[index]

    def path(self) -> Tuple[list, np.ndarray, np.ndarray]:
        """Return the stamps (K + 1,) [ns] from 0, lengths (K + 1, N) and rates (K + 1, N)."""
        stamps = list(self.offsets_ns) + [self.period_ns]
        return (stamps, np.vstack([self.lengths, self.end]),
                np.vstack([self.rates, self.rates[:1]]))


def plan(start: np.ndarray, end: np.ndarray, end_rates: np.ndarray,
         params: dict) -> Optional[Transition]:
    """
    Return the transition from shape `start` to shape `end`, None if they are one.

    Args:
        start: the shape left [m] (N,): the running stroke's first.
        end: the shape reached [m] (N,): the next stroke's first.
        end_rates: the next stroke's first rates [m/s] (N,).
        params: gait.rate, commands.max_rate.

    Returns:
        The transition: setpoints about 1/gait.rate apart, its duration at least one
        such interval.
    """
    start = np.asarray(start, dtype=float)
    end = np.asarray(end, dtype=float)
    if np.array_equal(start, end):
        return None
    change = end - start
    limit = params['commands.max_rate']
    # at least one setpoint interval; at most max_rate (1 - RATE_MARGIN): whole ns
    period_ns = max(1, int(round(NS / params['gait.rate'])))
    if limit < hardware.NO_LIMIT:
        period_ns = max(period_ns, math.ceil(float(np.abs(change).max()) * NS
                                             / (limit * (1.0 - RATE_MARGIN))))
    # setpoints about 1/gait.rate apart, each on the straight line at its own stamp
    steps = max(1, math.ceil(period_ns * params['gait.rate'] / NS - 1e-9))
    offsets = tuple((k * period_ns) // steps for k in range(steps))
    fractions = np.array(offsets, dtype=float) / period_ns
    lengths = start[None, :] + fractions[:, None] * change[None, :]
    rates = np.repeat((change * NS / period_ns)[None, :], steps, axis=0)
    return Transition(period_ns, offsets, lengths, rates, end,
                      np.asarray(end_rates, dtype=float))


def check(transition: Transition, friction: Friction, params: dict) -> None:
    """
    Raise ParamError if the transition passes a limit (as a stroke's check says it).

    Args:
        transition: the path.
        friction: the law commands.max_force is checked against (absolute units).
        params: the commands.* limits.
    """
    stamps, lengths, rates = transition.path()
    hardware.check_path(stamps, lengths, params, 'the transition to it', transition.rates)
    hardware.check_path_force(lengths, rates, friction, params, 'the transition to it')
