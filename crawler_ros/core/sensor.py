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
A position sensor on a crawler, as a real one measures it (no ROS).

The robot emulator node and the tests share this: the body moves exactly (the core's
integrator between setpoints, lengths linear in time between them), and a sensor
samples one material point at its own jittered rate, with Gaussian noise, latency,
dropped samples and a clock offset.
"""

from collections import deque
from dataclasses import dataclass
import math
from typing import Optional, Tuple

import numpy as np
import numpy.typing as npt

from .arrays import FloatArray, StampArray
from .friction import Friction
from .integrate import integrate_interval
from .schedule import NS, Schedule


@dataclass(frozen=True)
class SensorModel:
    """rate [Hz] with +-jitter (fraction), noise [m] (1 sigma), latency [s], drop, offset [s]."""

    rate: float = 87.0
    jitter: float = 0.3
    noise: float = 1e-4
    latency_min: float = 0.005
    latency_max: float = 0.020
    drop: float = 0.02
    clock_offset: float = 0.0
    point: float = 0.0  # the material point X / L (0: the left end x1)

    def __post_init__(self):
        checks = (('rate', self.rate > 0.0), ('jitter', 0.0 <= self.jitter < 1.0),
                  ('noise', self.noise >= 0.0), ('drop', 0.0 <= self.drop < 1.0),
                  ('latency', 0.0 <= self.latency_min <= self.latency_max),
                  ('point', 0.0 <= self.point <= 1.0))
        for name, ok in checks:
            if not ok:
                raise ValueError(f'sensor: invalid {name} in {self!r}')

    def next_interval(self, rng: np.random.Generator) -> float:
        """Seconds to the next measurement: 1/rate, jittered uniformly by +-jitter."""
        return (1.0 + self.jitter * rng.uniform(-1.0, 1.0)) / self.rate

    def times(self, start_ns: int, stop_ns: int, rng: np.random.Generator) -> StampArray:
        """Measurement times [ns] (true time) in [start_ns, stop_ns)."""
        out, t = [], float(start_ns) + rng.uniform(0.0, 1.0) * NS / self.rate
        while t < stop_ns:
            out.append(int(t))
            t += self.next_interval(rng) * NS
        return np.array(out, dtype=np.int64)

    def observe(self, times_ns: npt.ArrayLike, positions: npt.ArrayLike,
                rng: np.random.Generator) -> Tuple[StampArray, FloatArray, FloatArray]:
        """Return (header stamps [ns], measured x [m], latencies [s]) of the samples kept."""
        times_ns = np.asarray(times_ns, dtype=np.int64)
        keep = rng.uniform(size=len(times_ns)) >= self.drop
        measured = np.asarray(positions, dtype=float) + rng.normal(0.0, self.noise,
                                                                   len(times_ns))
        latency = rng.uniform(self.latency_min, self.latency_max, len(times_ns))
        stamps = times_ns + int(round(self.clock_offset * NS))
        return stamps[keep], measured[keep], latency[keep]


def point_position(x1: float, lengths: npt.ArrayLike, point: float) -> float:
    """Return x [m] of the material point X = point L: x1 plus the body's length before it."""
    lengths = np.asarray(lengths, dtype=float)
    covered = point * len(lengths)  # reference segments are equal: X in segment units
    whole = int(min(covered, len(lengths)))
    partial = lengths[whole] * (covered - whole) if whole < len(lengths) else 0.0
    return float(x1 + lengths[:whole].sum() + partial)


class Body:
    """The body driven through setpoints: x at any time of its recent history."""

    def __init__(self, friction: Friction, lengths: Optional[npt.ArrayLike] = None,
                 stamp_ns: Optional[int] = None,
                 history: int = 4096):
        self.friction = friction
        self.history = deque(maxlen=history)  # (stamp_ns, lengths, x1) at each setpoint
        if lengths is not None:
            self.history.append((stamp_ns, np.asarray(lengths, dtype=float), 0.0))

    @property
    def stamp_ns(self) -> Optional[int]:
        """Stamp [ns] of the last setpoint, None before the first."""
        return self.history[-1][0] if self.history else None

    def command(self, stamp_ns: int, lengths: npt.ArrayLike) -> bool:
        """
        Move to `lengths` [m] at `stamp_ns`, linearly from the last setpoint; True if it moved.

        False if `stamp_ns` is not after the last setpoint (the body is left as it was).
        """
        lengths = np.asarray(lengths, dtype=float)
        if not self.history:
            self.history.append((stamp_ns, lengths, 0.0))
            return True
        last, previous, x1 = self.history[-1]
        if stamp_ns <= last:
            return False
        x1 += integrate_interval(previous, lengths, (stamp_ns - last) / NS, self.friction)
        self.history.append((stamp_ns, lengths, x1))
        return True

    def at(self, t_ns: int, point: float = 0.0) -> Optional[float]:
        """
        Return x [m] of the material point at t_ns, None if outside the history.

        After the last setpoint the body holds still (`hold`: the caller decides).
        """
        if not self.history or t_ns < self.history[0][0]:
            return None
        k = len(self.history) - 1  # from the end: the sensor reads the recent past
        while k > 0 and self.history[k][0] > t_ns:
            k -= 1
        t0, l0, x0 = self.history[k]
        if t0 == t_ns or k == len(self.history) - 1:
            return point_position(x0, l0, point)
        t1, l1, _ = self.history[k + 1]
        fraction = (t_ns - t0) / (t1 - t0)
        lengths = l0 + fraction * (l1 - l0)
        x1 = x0 + integrate_interval(l0, lengths, (t_ns - t0) / NS, self.friction)
        return point_position(x1, lengths, point)


def positions(schedule: Schedule, friction: Friction, cycles: int, times_ns: npt.ArrayLike,
              point: float = 0.0) -> FloatArray:
    """Exact x [m] of a material point at times [ns] (increasing) of a run starting at 0."""
    body = Body(friction)
    times_ns = np.asarray(times_ns, dtype=np.int64)
    out = np.empty(len(times_ns))
    index, total = 0, cycles * schedule.samples
    body.command(schedule.stamp_ns(0), schedule.sample(0)[0])
    for k, t in enumerate(times_ns):
        if t < schedule.stamp_ns(0):  # at rest before the first setpoint
            out[k] = point_position(0.0, schedule.sample(0)[0], point)
            continue
        while index < total and schedule.stamp_ns(index) < t:
            index += 1
            body.command(schedule.stamp_ns(index), schedule.sample(index)[0])
        out[k] = body.at(int(t), point)
    return out


def measured_run(schedule: Schedule, friction: Friction, cycles: int, sensor: SensorModel,
                 seed: int = 0) -> Tuple[StampArray, FloatArray]:
    """
    Odometry a sensor would give of `cycles` cycles from 0: (stamps [ns], x [m]).

    The sensor runs from an eighth of a period before the first cycle (the body at rest)
    to an eighth after the last, so that every boundary is bracketed.
    """
    rng = np.random.default_rng(seed)
    margin = schedule.period_ns // 8
    times = sensor.times(-margin, cycles * schedule.period_ns + margin, rng)
    stamps, x, _ = sensor.observe(times, positions(schedule, friction, cycles + 1, times,
                                                   sensor.point), rng)
    return stamps, x


@dataclass(frozen=True)
class SeenOdometry:
    """
    A sensor as its odometry shows it: a SensorModel to simulate it, and its worst gap.

    Attributes:
        sensor: rate, jitter, noise and drops estimated from the samples.
        largest_gap: the longest interval between two samples [s].
        samples: how many samples it was estimated from.
    """

    sensor: SensorModel
    largest_gap: float
    samples: int

    def merged(self, other: 'SeenOdometry') -> 'SeenOdometry':
        """Return the worse of two (the slower rate, more jitter, noise and drops)."""
        a, b = self.sensor, other.sensor
        return SeenOdometry(SensorModel(min(a.rate, b.rate), max(a.jitter, b.jitter),
                                        max(a.noise, b.noise), drop=max(a.drop, b.drop)),
                            max(self.largest_gap, other.largest_gap),
                            self.samples + other.samples)


def seen(stamps_ns: npt.ArrayLike, x: npt.ArrayLike, window: int = 8) -> SeenOdometry:
    """
    Estimate the sensor from its samples: (stamps [ns], x [m]), stamps increasing.

    The rate is that of the intervals not widened by a drop (under 1.5 x the median); the
    jitter their largest relative deviation; drops what the span misses at that rate; the
    noise the median residual variance of quadratics in time over `window` consecutive
    samples (the estimator's boundary rule), corrected to a mean (chi2 with window - 3
    degrees of freedom: median / mean ~ 1 - 2 / (9 dof), cubed).
    """
    stamps = np.asarray(stamps_ns, dtype=np.int64)
    x = np.asarray(x, dtype=float)
    if len(stamps) < window + 1:
        raise ValueError(f'sensor: {len(stamps)} sample(s) are too few to estimate it')
    gaps = np.diff(stamps) / NS
    median = float(np.median(gaps))
    regular = gaps[gaps < 1.5 * median]
    rate = 1.0 / float(np.mean(regular))
    jitter = min(float(np.max(np.abs(regular * rate - 1.0))), 0.9)
    expected = (stamps[-1] - stamps[0]) / NS * rate + 1.0
    drop = min(max(1.0 - len(stamps) / expected, 0.0), 0.9)
    variances = []
    for start in range(0, len(stamps) - window + 1, window):
        t = (stamps[start:start + window] - stamps[start]) / NS
        y = x[start:start + window] - x[start]
        _, residuals, *_ = np.polyfit(t / max(t[-1], 1e-9), y, 2, full=True)
        variances.append(float(residuals[0]) / (window - 3) if len(residuals) else 0.0)
    dof = window - 3
    noise = math.sqrt(float(np.median(variances)) / (1.0 - 2.0 / (9.0 * dof)) ** 3)
    return SeenOdometry(SensorModel(rate, jitter, noise, drop=drop), float(gaps.max()),
                        len(stamps))
