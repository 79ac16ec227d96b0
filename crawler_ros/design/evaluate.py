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
A population of strokes on one or many laws, in one call of the batch kernel.

A polygon or a loop is integrated on its K legs (each leg a linear change of the lengths:
exact, the same value as its sampled schedule to rounding); any other stroke on the
setpoint intervals of its schedule, as `crawler simulate` integrates it. Every stroke is
paired with every law: rows (stroke, law, interval), one batch.step for all of them.
"""

from dataclasses import dataclass
from typing import Optional, Sequence, Tuple

from crawler_ros.core import metrics
from crawler_ros.core.arrays import FloatArray
from crawler_ros.core.batch import step
from crawler_ros.core.params import OBJECTIVES
from crawler_ros.core.schedule import Schedule
from crawler_ros.core.strokes import Stroke
import numpy as np
import numpy.typing as npt


@dataclass(frozen=True)
class Cycles:
    """
    One cycle of B strokes on M laws.

    displacement: (B, M) [m] of x1 per cycle; period: (B,) [s]; travel: (B,) [m], the sum
    over segments of the length each one runs through in a cycle, sum_i int |ldot_i| dt;
    fastest: (B,) [m/s], the fastest commanded rate (the secants between setpoints);
    dissipation (B, M) [J] and peak_force (B, M) [N] where core.metrics gave them (None
    else: the kernel's displacement alone).
    """

    displacement: np.ndarray
    period: np.ndarray
    travel: np.ndarray
    fastest: np.ndarray
    dissipation: Optional[np.ndarray] = None
    peak_force: Optional[np.ndarray] = None

    @property
    def speed(self) -> np.ndarray:
        """Mean velocity [m/s], (B, M)."""
        return self.displacement / self.period[:, None]

    @property
    def per_travel(self) -> np.ndarray:
        """Displacement per unit of actuator travel [m/m], (B, M)."""
        return self.displacement / self.travel[:, None]

    def objective(self, name: str) -> np.ndarray:
        """Return the objective `name`, (B, M)."""
        if name == 'speed':
            return self.speed
        if name == 'displacement':
            return self.per_travel
        if name == 'efficiency':
            # displacement per energy dissipated [m/J] (core.metrics)
            moved = self.dissipation > 0.0
            return np.where(moved, self.displacement / np.where(moved, self.dissipation, 1.0),
                            0.0)
        raise ValueError(f'objective {name!r}: one of {", ".join(OBJECTIVES)}')


def intervals(stroke: Stroke, setpoint_rate: float,
              samples: Optional[int] = None) -> Tuple[FloatArray, FloatArray, FloatArray]:
    """
    Return a stroke's cycle as linear pieces: start (n, N), end (n, N) [m], durations [s].

    A polygon or a loop: its legs; another piecewise-linear stroke: the pieces between its
    kinks (both exact: the schedule's intervals only cut them). A smooth stroke: the
    setpoint intervals of its schedule at `setpoint_rate`, or, with `samples`, at most
    that many a cycle (the search's estimate of a slow one).
    """
    if hasattr(stroke, 'legs'):
        return stroke.legs()
    if stroke.piecewise_linear:
        # straight between its kinks (a square wave): those pieces are exact
        times = np.append(stroke.kinks(), stroke.period)
        lengths = stroke.lengths(times)
        return lengths[:-1], lengths[1:], np.diff(times)
    if samples is not None:
        setpoint_rate = min(setpoint_rate, samples / stroke.period)
    return Schedule.of(stroke, setpoint_rate).intervals


def evaluate(strokes: Sequence[Stroke], laws: npt.ArrayLike, setpoint_rate: float,
             samples: Optional[int] = None) -> Cycles:
    """
    Integrate one cycle of every stroke on every law.

    Args:
        strokes: B strokes of one N.
        laws: (M, 4) tau_minus, tau_plus, mu_minus, mu_plus.
        setpoint_rate: setpoints per second of the schedules.
        samples: at most this many setpoints a cycle (see intervals), None: all.

    Returns cycles of shape (B, M).
    """
    pieces = [intervals(s, setpoint_rate, samples) for s in strokes]
    counts = np.array([len(p[2]) for p in pieces])
    return _integrate(np.concatenate([p[0] for p in pieces]),
                      np.concatenate([p[1] for p in pieces]),
                      np.concatenate([p[2] for p in pieces]), counts, laws)


def evaluate_legs(points: FloatArray, durations: FloatArray, laws: npt.ArrayLike) -> Cycles:
    """
    Integrate one cycle of P polygons or loops, given as arrays, on every law.

    Args:
        points: (P, K, N) vertices [m]; leg k runs from vertex k to vertex k + 1 (mod K).
        durations: (P, K) leg durations [s].
        laws: (M, 4).

    Returns cycles of shape (P, M).
    """
    count, k, n = points.shape
    start = points.reshape(count * k, n)
    end = np.roll(points, -1, axis=1).reshape(count * k, n)
    return _integrate(start, end, durations.reshape(-1), np.full(count, k), laws)


def _integrate(start, end, durations, counts, laws) -> Cycles:
    """Rows (stroke, interval) on every law in one batch.step; each stroke's sums."""
    laws = np.atleast_2d(np.asarray(laws, dtype=float))
    rows, m = len(durations), len(laws)
    if m == 1:
        steps = step(start, end, durations, laws[0])[None, :]
    else:
        steps = step(np.tile(start, (m, 1)), np.tile(end, (m, 1)), np.tile(durations, m),
                     np.repeat(laws, rows, axis=0)).reshape(m, rows)
    bounds = np.concatenate([[0], np.cumsum(counts)[:-1]])
    displacement = np.add.reduceat(steps, bounds, axis=1).T
    change = np.abs(end - start)
    travel = np.add.reduceat(change.sum(axis=1), bounds)
    fastest = np.maximum.reduceat((change / durations[:, None]).max(axis=1), bounds)
    period = np.add.reduceat(durations, bounds)
    return Cycles(displacement, period, travel, fastest)


def evaluate_metrics(strokes: Sequence[Stroke], laws: npt.ArrayLike,
                     setpoint_rate: float) -> Cycles:
    """
    Return the Cycles of B strokes on M laws with dissipation and peak force (core.metrics).

    Args:
        strokes: B strokes of one N.
        laws: (M, 4).
        setpoint_rate: setpoints per second of the schedules; LEGS_ONLY takes a
            piecewise-linear stroke on its kinks alone (one setpoint a cycle beside them).
    """
    laws = np.atleast_2d(np.asarray(laws, dtype=float))
    b, m = len(strokes), len(laws)
    found = metrics.evaluate([s for s in strokes for _ in range(m)], np.tile(laws, (b, 1)),
                             setpoint_rate)
    kernel = evaluate(strokes, laws[:1], setpoint_rate)
    return Cycles(found.displacement.reshape(b, m), kernel.period, kernel.travel,
                  kernel.fastest, found.dissipation.reshape(b, m),
                  found.peak_force.reshape(b, m))


# A setpoint rate so low that every schedule has one step a cycle: its kinks alone.
LEGS_ONLY = 1e-12
