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
The setpoint schedule of a stroke: what is sent, when, bit for bit.

Setpoint k = c n + j (cycle c, sample j of n) is stamped start + c period + offset_j in
integer nanoseconds and carries the lengths of sample j, the same table every cycle.
The integrator takes durations from stamp differences, so `crawler simulate`, the
nodes in real time (any start stamp) and in fast mode (start 0) all integrate the same
numbers and agree to the last bit (docs/interfaces.md, "Time and exactness").
"""

import bisect
from dataclasses import dataclass

import numpy as np

from .friction import Friction
from .integrate import integrate_interval

NS = 1_000_000_000


@dataclass(frozen=True)
class Schedule:
    """One cycle of samples: offsets [ns] from the cycle start, lengths (n, N), rates."""

    period_ns: int
    offsets_ns: tuple
    lengths: np.ndarray
    rates: np.ndarray

    @classmethod
    def of(cls, stroke, rate: float) -> 'Schedule':
        times = stroke.sample_times(rate, 1)[:-1]
        # a kink a rounding error away from a grid point is the same setpoint
        offsets, first = np.unique(np.round(times * NS).astype(np.int64), return_index=True)
        period_ns = int(round(stroke.period * NS))
        # a kink less than half a nanosecond before the period is the next cycle's start
        keep = offsets < period_ns
        offsets, times = offsets[keep], times[first[keep]]
        return cls(period_ns, tuple(int(v) for v in offsets),
                   stroke.lengths(times), stroke.rates(times))

    @property
    def samples(self) -> int:
        return len(self.offsets_ns)

    def stamp_ns(self, index: int, start_ns: int = 0) -> int:
        cycle, sample = divmod(index, self.samples)
        return start_ns + cycle * self.period_ns + self.offsets_ns[sample]

    def sample(self, index: int):
        """Lengths and rates of setpoint `index`."""
        return self.lengths[index % self.samples], self.rates[index % self.samples]

    def index_of(self, stamp_ns: int, start_ns: int = 0):
        """Return the index whose stamp is exactly stamp_ns, or None."""
        cycle, rest = divmod(stamp_ns - start_ns, self.period_ns)
        if cycle < 0:
            return None
        position = bisect.bisect_left(self.offsets_ns, rest)  # a tuple: no array per call
        if position < self.samples and self.offsets_ns[position] == rest:
            return cycle * self.samples + position
        return None

    def describe(self) -> dict:
        return {'period_ns': self.period_ns, 'offsets_ns': list(self.offsets_ns)}


def interval_displacements(schedule: Schedule, friction: Friction) -> np.ndarray:
    """Displacement over each of the n setpoint intervals of a cycle (the same every cycle)."""
    steps = np.empty(schedule.samples)
    for j in range(schedule.samples):
        previous, _ = schedule.sample(j)
        current, _ = schedule.sample(j + 1)
        duration = (schedule.stamp_ns(j + 1) - schedule.stamp_ns(j)) / NS
        steps[j] = integrate_interval(previous, current, duration, friction)
    return steps


def run_cycles(schedule: Schedule, friction: Friction, cycles: int) -> np.ndarray:
    """x1 after every setpoint over `cycles` cycles, accumulated as the simulator does."""
    steps = interval_displacements(schedule, friction)
    x = np.empty(cycles * schedule.samples + 1)
    x[0] = position = 0.0
    for k in range(1, len(x)):
        position += steps[(k - 1) % schedule.samples]
        x[k] = position
    return x


def cycle_displacements(schedule: Schedule, friction: Friction, cycles: int) -> np.ndarray:
    """Per-cycle displacement of x1: differences of x1 at the cycle boundaries."""
    x = run_cycles(schedule, friction, cycles)
    return np.diff(x[::schedule.samples])
