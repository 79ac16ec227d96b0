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
What one cycle of a stroke costs and gives, for many strokes at once (no ROS).

`evaluate(strokes, frictions, rate)` runs each stroke's setpoint schedule (the lengths
move linearly between setpoints, as the simulator integrates them) and returns, per
stroke, the exact displacement of the cycle (the batch kernel) and what the balance (2.6)
implies beside it, from the balanced velocity at Gauss-Legendre nodes of every setpoint
interval:

- dissipation [J]: the energy the substrate takes in a cycle, int int -f(v) v ds dt, with
  f from (2.1). In quasi-static motion it equals the actuators' work.
- stick_fraction: the time average of the fraction of the body's length at rest (v = 0 on
  a finite length: the sticking of stick-slip, section 4.1).
- peak_force [N]: the largest |N(s, t)| of the internal force N(s) = -int_0^s f ds (the
  tension carried across s, from the balance of [0, s]). Where the body sticks in
  separate parts their reactions are statically indeterminate in this rigid-plastic model:
  they are taken at one common force per length, the one the balance needs.

The displacement is exact (the kernel's). The integrals over time are Gauss-Legendre
sums (`nodes` per setpoint interval): exact where the integrand is a polynomial of the
node count's degree in time, as on a breather, and of first order at a stick event inside
an interval. The peak force is the maximum over the nodes and both ends of every interval.
"""

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .batch import law_array, Laws, velocities
from .friction import Friction
from .schedule import batch_cycle_displacements, Schedule
from .strokes import Stroke


@dataclass(frozen=True)
class CycleMetrics:
    """Per-stroke figures of one cycle, each an array of shape (B,)."""

    displacement: np.ndarray    # [m] of x1 (any material point) over the cycle
    period: np.ndarray          # [s]
    speed: np.ndarray           # [m/s] displacement / period
    dissipation: np.ndarray     # [J] energy dissipated by friction (= the actuators' work)
    efficiency: np.ndarray      # [m/J] displacement / dissipation (0 where nothing moves)
    travel: np.ndarray          # [m] actuator travel: sum over segments of int |ldot_i| dt
    stick_fraction: np.ndarray  # time average of the body's fraction at rest
    peak_force: np.ndarray      # [N] max |N(s, t)| over the body and the cycle


# (row, segment) elements evaluated in one call: a few dozen arrays of this size (4 MB each)
_ROWS_BLOCK = 1 << 19
# A velocity this small against the body's velocity scale is rest (a stick).
_REST = 1e-12


def evaluate(strokes: Sequence[Stroke], frictions: Laws, rate: float,
             nodes: int = 4) -> CycleMetrics:
    """
    Return the CycleMetrics of one cycle of each stroke.

    Args:
        strokes: a sequence of strokes (any mix of kinds and N).
        frictions: one Friction, one per stroke, or an array (len(strokes), 4).
        rate: setpoints per second (the schedule of `Schedule.of(stroke, rate)`).
        nodes: Gauss-Legendre nodes per setpoint interval for the integrals over time.

    Returns:
        CycleMetrics with arrays of shape (len(strokes),).
    """
    strokes = list(strokes)
    laws = law_array(frictions, len(strokes))
    displacement = batch_cycle_displacements(strokes, laws, rate)
    period = np.array([s.period for s in strokes], dtype=float)
    figures = np.zeros((len(strokes), 4))    # dissipation, travel, time at rest, peak
    groups = {}
    for index, stroke in enumerate(strokes):
        groups.setdefault(stroke.n_segments, []).append(index)
    for n, members in groups.items():
        pending, rows = [], 0
        for index in members:
            intervals = Schedule.of(strokes[index], rate).intervals
            pending.append((index, intervals))
            rows += len(intervals[2]) * (nodes + 2)
            if rows * n >= _ROWS_BLOCK:    # long bodies: a few strokes a call
                _integrals(pending, laws, nodes, figures)
                pending, rows = [], 0
        if pending:
            _integrals(pending, laws, nodes, figures)
    dissipation, travel, resting, peak = figures.T
    moved = dissipation > 0.0
    efficiency = np.where(moved, displacement / np.where(moved, dissipation, 1.0), 0.0)
    return CycleMetrics(displacement, period, displacement / period, dissipation,
                        efficiency, travel, resting / period, peak)


def peak_force(lengths: np.ndarray, rates: np.ndarray, friction: Friction) -> float:
    """
    Return the largest internal force |N| [N] over a path's shapes.

    Args:
        lengths: the shapes (K, N) [m].
        rates: each shape's length rates (K, N) [m/s].
        friction: one Friction.

    Returns:
        max |N(s)| over the body and the K shapes, as `evaluate` takes it at each shape.
    """
    lengths = np.atleast_2d(np.asarray(lengths, dtype=float))
    rates = np.atleast_2d(np.asarray(rates, dtype=float))
    laws = law_array(friction, len(lengths))
    _, _, force = _state(lengths, rates, velocities(lengths, rates, laws), laws)
    return float(np.max(force))


def _integrals(pending, laws, nodes: int, figures) -> None:
    """
    Fill figures[index] for the (stroke index, intervals) pending, in one balance call.

    Each interval is evaluated at its Gauss nodes (the integrals) and at both ends (the
    peak force only), with the rates of the interval: the lengths move linearly in it.
    """
    x, w = np.polynomial.legendre.leggauss(nodes)
    fractions = np.concatenate([0.5 * (x + 1.0), [0.0, 1.0]])
    start = np.concatenate([p[0] for _, p in pending])
    end = np.concatenate([p[1] for _, p in pending])
    durations = np.concatenate([p[2] for _, p in pending])
    owners = np.concatenate([np.full(len(p[2]), i) for i, p in pending])
    n, per = start.shape[1], len(fractions)
    lengths = (start[:, None, :] + fractions[None, :, None]
               * (end - start)[:, None, :]).reshape(-1, n)
    rates = np.repeat((end - start) / durations[:, None], per, axis=0)
    row_laws = np.repeat(laws[owners], per, axis=0)
    power, at_rest, force = _state(lengths, rates, velocities(lengths, rates, row_laws),
                                   row_laws)
    gauss = 0.5 * w[None, :] * durations[:, None]
    size = len(figures)
    figures[:, 0] += np.bincount(owners, (power.reshape(-1, per)[:, :nodes] * gauss)
                                 .sum(axis=1), size)
    figures[:, 1] += np.bincount(owners, np.abs(end - start).sum(axis=1), size)
    figures[:, 2] += np.bincount(owners, (at_rest.reshape(-1, per)[:, :nodes] * gauss)
                                 .sum(axis=1), size)
    np.maximum.at(figures[:, 3], owners, force.reshape(-1, per).max(axis=1))


def _state(lengths, rates, u, laws):
    """
    Return, per row, the dissipated power [W], the fraction at rest, and max |N| [N].

    Segment i's material velocity runs linearly from a = u + V_i to b = u + V_{i+1},
    V_i the sum of the rates before it (2.5); its friction and power are the means of
    f and -f v over [a, b], from their antiderivatives on each branch of (2.1).
    """
    tm, tp, mm, mp = (laws[:, k:k + 1] for k in range(4))   # (rows, 1): each row's law
    offsets = np.zeros((len(u), lengths.shape[1] + 1))
    np.cumsum(rates, axis=1, out=offsets[:, 1:])
    a = u[:, None] + offsets[:, :-1]
    b = u[:, None] + offsets[:, 1:]
    scale = np.abs(u) + np.abs(offsets).max(axis=1)
    rest = _REST * np.where(scale > 0.0, scale, 1.0)[:, None]
    stuck = (a == b) & (np.abs(a) <= rest)
    mean_f = _mean_force(a, b, tm, tp, mm, mp)
    mean_power = _mean_power(a, b, tm, tp, mm, mp)
    mean_f = np.where(stuck, 0.0, mean_f)
    mean_power = np.where(stuck, 0.0, mean_power)
    # the stuck parts carry what the rest does not (their common force per length)
    stuck_length = (lengths * stuck).sum(axis=1)
    moving_force = (lengths * mean_f).sum(axis=1)
    share = np.where(stuck_length > 0.0, -moving_force / np.where(
        stuck_length > 0.0, stuck_length, 1.0), 0.0)
    mean_f = np.where(stuck, share[:, None], mean_f)
    tension = np.zeros_like(offsets)
    np.cumsum(-lengths * mean_f, axis=1, out=tension[:, 1:])
    # inside a segment whose velocity changes sign, N is extremal at the rest point
    crossing = _straddles(a, b)
    width = np.where(crossing, b - a, 1.0)
    at_zero = tension[:, :-1] + lengths * _force_antiderivative(a, tm, tp, mm, mp) / width
    inner = np.where(crossing, np.abs(at_zero), 0.0)
    force = np.maximum(np.abs(tension).max(axis=1), inner.max(axis=1))
    total = lengths.sum(axis=1)
    power = (lengths * mean_power).sum(axis=1)
    return power, stuck_length / total, force


def _mean_force(a, b, tm, tp, mm, mp):
    """Mean of f (2.1) over velocities running linearly from a to b."""
    middle = 0.5 * (a + b)
    # on one branch f is linear: its mean is its value at the middle, exactly
    one_side = np.where(middle < 0.0, tm - mm * middle, -tp - mp * middle)
    return np.where(_straddles(a, b), _spread(a, b, _force_antiderivative, tm, tp, mm, mp),
                    np.where((a == 0.0) & (b == 0.0), 0.0, one_side))


def _mean_power(a, b, tm, tp, mm, mp):
    """Mean of -f(v) v >= 0 over velocities running linearly from a to b."""
    middle = 0.5 * (a + b)
    square = (a * a + a * b + b * b) / 3.0
    one_side = np.where(middle < 0.0, -tm * middle + mm * square, tp * middle + mp * square)
    return np.where(_straddles(a, b), _spread(a, b, _power_antiderivative, tm, tp, mm, mp),
                    one_side)


def _straddles(a, b):
    return (a < 0.0) & (b > 0.0) | (a > 0.0) & (b < 0.0)


def _spread(a, b, antiderivative, tm, tp, mm, mp):
    """(G(b) - G(a)) / (b - a) where a and b have opposite signs (no cancellation of b - a)."""
    width = np.where(_straddles(a, b), b - a, 1.0)
    return (antiderivative(b, tm, tp, mm, mp) - antiderivative(a, tm, tp, mm, mp)) / width


def _force_antiderivative(v, tm, tp, mm, mp):
    """Return int_0^v f(w) dw for (2.1)."""
    return np.where(v < 0.0, tm * v - 0.5 * mm * v * v, -tp * v - 0.5 * mp * v * v)


def _power_antiderivative(v, tm, tp, mm, mp):
    """Return int_0^v -f(w) w dw."""
    cube = v * v * v / 3.0
    return np.where(v < 0.0, -0.5 * tm * v * v + mm * cube, 0.5 * tp * v * v + mp * cube)
