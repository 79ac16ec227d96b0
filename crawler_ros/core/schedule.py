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
from functools import cached_property
from typing import Iterable, Optional, Tuple

import numpy as np

from . import kernel
from .arrays import FloatArray, StampArray
from .batch import law_array, Laws, step
from .friction import Friction
from .strokes import Stroke

NS = 1_000_000_000


@dataclass(frozen=True)
class Schedule:
    """One cycle of samples: offsets [ns] from the cycle start, lengths (n, N), rates."""

    period_ns: int
    offsets_ns: Tuple[int, ...]
    lengths: FloatArray
    rates: FloatArray

    @classmethod
    def of(cls, stroke: Stroke, rate: float) -> 'Schedule':
        """Return the schedule of `stroke` at `rate` setpoints per second, its kinks added."""
        times = stroke.sample_times(rate, 1)[:-1]
        # a kink a rounding error away from a grid point is the same setpoint
        offsets, first = np.unique(np.round(times * NS).astype(np.int64), return_index=True)
        period_ns = int(round(stroke.period * NS))
        # a kink less than half a nanosecond before the period is the next cycle's start
        keep = offsets < period_ns
        offsets, times = offsets[keep], times[first[keep]]
        # tolist: Python ints, as int() of each gives, without a call per offset
        return cls(period_ns, tuple(offsets.tolist()),
                   stroke.lengths(times), stroke.rates(times))

    @property
    def samples(self) -> int:
        """Return n, the setpoints of one cycle."""
        return len(self.offsets_ns)

    def stamp_ns(self, index: int, start_ns: int = 0) -> int:
        """Return the stamp [ns] of setpoint `index`: start + c period + offset_j."""
        cycle, sample = divmod(index, self.samples)
        return start_ns + cycle * self.period_ns + self.offsets_ns[sample]

    def sample(self, index: int) -> Tuple[FloatArray, FloatArray]:
        """Return the lengths (N,) [m] and rates (N,) [m/s] of setpoint `index`."""
        return self.lengths[index % self.samples], self.rates[index % self.samples]

    def index_of(self, stamp_ns: int, start_ns: int = 0) -> Optional[int]:
        """Return the index whose stamp is exactly stamp_ns, or None."""
        cycle, rest = divmod(stamp_ns - start_ns, self.period_ns)
        if cycle < 0:
            return None
        position = bisect.bisect_left(self.offsets_ns, rest)  # a tuple: no array per call
        if position < self.samples and self.offsets_ns[position] == rest:
            return cycle * self.samples + position
        return None

    @cached_property
    def interval_stamps_ns(self) -> StampArray:
        """Return stamp_ns(j) for j = 0 .. n: the ends of a cycle's n intervals [ns]."""
        return np.array(self.offsets_ns + (self.period_ns + self.offsets_ns[0],),
                        dtype=np.int64)

    @cached_property
    def intervals(self) -> Tuple[FloatArray, FloatArray, FloatArray]:
        """Return a cycle's n intervals: start and end lengths (n, N) [m], durations (n,) [s]."""
        following = np.roll(self.lengths, -1, axis=0)
        return (kernel.array(self.lengths), kernel.array(following),
                np.diff(self.interval_stamps_ns) / NS)

    def describe(self) -> dict:
        """Return the schedule as a JSON object: period_ns and offsets_ns [ns]."""
        return {'period_ns': self.period_ns, 'offsets_ns': list(self.offsets_ns)}


def intervals(schedule: Schedule) -> Tuple[FloatArray, FloatArray, FloatArray]:
    """Return a cycle's n intervals: start and end lengths (n, N) [m], durations (n,) [s]."""
    return schedule.intervals


def interval_displacements(schedule: Schedule, friction: Friction) -> FloatArray:
    """Displacement [m] over each of the n setpoint intervals of a cycle (the same every cycle)."""
    start, end, durations = schedule.intervals
    out = np.empty(len(durations))
    # one law for every row: (1, 4) (batch.step checks shapes and fills (n, 4))
    kernel.integrate_rows(start, end, durations, np.array([friction.law]), out)
    return out


def run_cycles(schedule: Schedule, friction: Friction, cycles: int) -> FloatArray:
    """x1 [m] after every setpoint over `cycles` cycles, accumulated as the simulator does."""
    steps = interval_displacements(schedule, friction)
    x = np.empty(cycles * schedule.samples + 1)
    x[0] = position = 0.0
    for k in range(1, len(x)):
        position += steps[(k - 1) % schedule.samples]
        x[k] = position
    return x


def cycle_displacements(schedule: Schedule, friction: Friction, cycles: int) -> FloatArray:
    """Per-cycle displacement [m] of x1: differences of x1 at the cycle boundaries."""
    x = run_cycles(schedule, friction, cycles)
    return np.diff(x[::schedule.samples])


def batch_cycle_displacements(strokes: Iterable[Stroke], frictions: Laws,
                              rate: float) -> FloatArray:
    """
    Return the displacement [m] over one cycle of each stroke, as `crawler simulate` gives it.

    strokes: a sequence of strokes (any mix of kinds and N); frictions: one Friction, one
    per stroke, or an array (len(strokes), 4); rate: setpoints per second. The intervals
    of the strokes of one N go through batch.step together (up to _BLOCK lengths a call);
    each stroke's are then summed in order, as the simulator accumulates x1 (run_cycles).
    """
    strokes = list(strokes)
    laws = law_array(frictions, len(strokes))
    out = np.empty(len(strokes))
    groups = {}
    for index, stroke in enumerate(strokes):
        groups.setdefault(stroke.n_segments, []).append(index)
    for members in groups.values():
        pending, size = [], 0
        for index in members:
            part = intervals(Schedule.of(strokes[index], rate))
            pending.append((index, part))
            size += part[0].size
            if size >= _BLOCK:    # large bodies: a few strokes a call, not gigabyte arrays
                _block_cycles(pending, laws, out)
                pending, size = [], 0
        if pending:
            _block_cycles(pending, laws, out)
    return out


def _block_cycles(pending, laws, out) -> None:
    """Integrate the (stroke index, intervals) pending in one step call; sum each in order."""
    members = [index for index, _ in pending]
    parts = [part for _, part in pending]
    owners = np.concatenate([np.full(len(p[2]), index) for index, p in zip(members, parts)])
    # one stroke (a large body fills a block alone): its arrays as they are, not copies
    # (at N = 1000 two of 11 MB, whose fresh pages cost more than the copying)
    start, end, durations = parts[0] if len(parts) == 1 else (
        np.concatenate([p[k] for p in parts]) for k in range(3))
    steps = step(start, end, durations, laws[owners])
    offset = 0
    for index, p in zip(members, parts):
        n = len(p[2])
        position = 0.0
        for value in steps[offset:offset + n]:
            position += value
        out[index] = position
        offset += n


_BLOCK = 1 << 20    # lengths (8 MB) per batch call, at least one stroke


def sampled_run(stroke: Stroke, friction: Friction, rate: float,
                cycles: int = 1) -> Tuple[FloatArray, FloatArray, FloatArray]:
    """
    Stamps [s] (K,), lengths (K, N) [m] and x1 [m] (K,) at every setpoint of `cycles` cycles.

    K = cycles n + 1: the setpoints a gait generator sends for `stroke` at `rate`
    setpoints per second, integrated as the simulator integrates them (run_cycles).
    """
    schedule = Schedule.of(stroke, rate)
    count = cycles * schedule.samples + 1
    stamps = np.array([schedule.stamp_ns(k) for k in range(count)], dtype=np.int64)
    lengths = schedule.lengths[np.arange(count) % schedule.samples]
    return stamps / NS, lengths, run_cycles(schedule, friction, cycles)
