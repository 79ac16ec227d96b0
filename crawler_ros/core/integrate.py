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
Exact time integration of x1 over piecewise-linear length histories.

Between two setpoints every length moves linearly, so the rates are constant and the
breakpoints of F fixed (see balance.py). The interval is split at the times where the
root enters or leaves a breakpoint (each is where F(b -, s) or F(b +, s), linear in s,
crosses zero); on a stick u is the breakpoint and integrates exactly; on a piece u(s)
is the decreasing root of a quadratic whose coefficients are linear in s, smooth, and
is integrated by Gauss-Legendre to 1e-12 relative (exact where u is constant).

u is constant, and the interval integrates in closed form as u * duration, when F(u, s)
is F(u, 0) times a positive factor: one segment, or lengths that all scale by one factor
(a breather: l_i(s) = (1 + c s) l_i), or a law with a free side (u is then the extreme
breakpoint, fixed while the rates are). A body that reduces to a few elements (a square
wave: two moving segments and the rigid runs between them, balance.reduce_body) goes
through the plain-float engine, a larger one through the numpy table; both split and
integrate alike. The result depends only on the arguments (no state between calls).
"""

import math

import numpy as np

from .balance import (free_side, law_of, piece_root, PiecewiseForce, reduce_body,
                      single_velocity, small_root, SmallForce, solve_velocity)
from .friction import Friction

_NODES = {n: np.polynomial.legendre.leggauss(n) for n in (8, 16)}
_LISTS = {n: (x.tolist(), w.tolist()) for n, (x, w) in _NODES.items()}
_RELATIVE = 1e-14
_MAX_PARTS = 200


def _gauss(fun, a: float, b: float, n: int) -> float:
    x, w = _NODES[n]
    half = 0.5 * (b - a)
    return half * float(w @ fun(a + half * (x + 1.0)))


def _gauss_lists(fun, a: float, b: float, n: int) -> float:
    x, w = _LISTS[n]
    half = 0.5 * (b - a)
    total = 0.0
    for xi, wi in zip(x, w):
        total += wi * fun(a + half * (xi + 1.0))
    return half * total


def _integrate_smooth(fun, a: float, b: float, scale: float, gauss=_gauss) -> float:
    """
    Adaptive Gauss-Legendre (8 against 16 nodes), refining the worst part first.

    u(s) is analytic on a piece, so a few subdivisions reach 1e-14; the budget only
    guards against a pathological piece (then the best estimate is returned).
    """
    parts = [(a, b, gauss(fun, a, b, 16), gauss(fun, a, b, 8))]
    for _ in range(_MAX_PARTS):
        total = sum(p[2] for p in parts)
        errors = [abs(p[2] - p[3]) for p in parts]
        if sum(errors) <= _RELATIVE * max(abs(total), scale * (b - a)):
            return total
        worst = max(range(len(errors)), key=errors.__getitem__)
        lo, hi, _, _ = parts.pop(worst)
        mid = 0.5 * (lo + hi)
        parts += [(lo, mid, gauss(fun, lo, mid, 16), gauss(fun, lo, mid, 8)),
                  (mid, hi, gauss(fun, mid, hi, 16), gauss(fun, mid, hi, 8))]
    return sum(p[2] for p in parts)


def _crossings(values_at, start: float, stop: float):
    """Return the times in (start, stop) where linear functions f0 + s f1 cross zero."""
    times = []
    for f0, f1 in values_at:
        if f1 != 0.0:
            t = -f0 / f1
            if start < t < stop:
                times.append(t)
    return times


def _value(coefficients, u):
    return (coefficients[0] * u + coefficients[1]) * u + coefficients[2]


def _segment_integral(force, start: float, stop: float, scale: float):
    """Integral of u over [start, stop], split where the state changes (the numpy table)."""
    if not stop > start:
        return 0.0
    mid = 0.5 * (start + stop)
    where, index = force.locate(mid)
    if where == 'stick':
        b = force.breakpoints[index]
        sides = (force.piece(index), force.piece(index + 1))
        checks = [(_value(side[0], b), _value(side[1], b)) for side in sides]
    else:
        coefficients = force.piece(index)
        checks = [(_value(coefficients[0], edge), _value(coefficients[1], edge))
                  for edge in force.piece_interval(index) if np.isfinite(edge)]
    crossings = _crossings(checks, start, stop)
    low = max([t for t in crossings if t <= mid], default=start)
    high = min([t for t in crossings if t > mid], default=stop)
    if where == 'stick':
        inner = float(b) * (high - low)
    else:
        def fun(s):
            return piece_root(force, index, s, coefficients)
        inner = _integrate_smooth(fun, low, high, scale)
    return (_segment_integral(force, start, low, scale) + inner
            + _segment_integral(force, high, stop, scale))


def _segment_small(force: SmallForce, start: float, stop: float, scale: float):
    """Integrate the same way on the plain-float engine."""
    if not stop > start:
        return 0.0
    mid = 0.5 * (start + stop)
    where, index = force.locate(mid)
    if where == 'stick':
        b = force.points[index]
        sides = (force.piece(index), force.piece(index + 1))
        checks = [(_value(side[0], b), _value(side[1], b)) for side in sides]
    else:
        f0, f1 = force.piece(index)
        edges = force.piece_interval(index)
        checks = [(_value(f0, edge), _value(f1, edge)) for edge in edges
                  if math.isfinite(edge)]
    crossings = _crossings(checks, start, stop)
    low = max([t for t in crossings if t <= mid], default=start)
    high = min([t for t in crossings if t > mid], default=stop)
    if where == 'stick':
        inner = b * (high - low)
    else:
        (a0, b0, c0), (a1, b1, c1) = f0, f1
        below, above = edges
        outer = force.is_outer(index)

        def fun(s):
            return small_root(a0 + s * a1, b0 + s * b1, c0 + s * c1, below, above, outer)
        if a1 == b1 == c1 == 0.0:
            inner = fun(mid) * (high - low)   # F does not move: u is constant
        else:
            inner = _integrate_smooth(fun, low, high, scale, _gauss_lists)
    return (_segment_small(force, start, low, scale) + inner
            + _segment_small(force, high, stop, scale))


def integrate_interval(start_lengths, end_lengths, duration: float,
                       friction: Friction) -> float:
    """Displacement of the left end x1 while the lengths move linearly over `duration`."""
    law = law_of(friction)
    if len(start_lengths) == 1:
        # one segment: F(u, s) = l(s) phi(u), u constant (3.2)
        rate = (float(end_lengths[0]) - float(start_lengths[0])) / duration
        return single_velocity(rate, law) * duration
    start_lengths = np.asarray(start_lengths, dtype=float)
    end_lengths = np.asarray(end_lengths, dtype=float)
    rates = (end_lengths - start_lengths) / duration
    if free_side(law):
        # u is the extreme breakpoint, fixed while the rates are
        return solve_velocity(start_lengths, rates, friction) * duration
    ratio = end_lengths / start_lengths
    if bool(np.all(ratio == ratio[0])):
        # one scale factor (a breather): the velocity is linear along the whole body,
        # which balances as one segment of the total length and rate
        return single_velocity(float(np.sum(rates)), law) * duration
    return general_interval(start_lengths, rates, duration, friction)


def general_interval(start_lengths: np.ndarray, rates: np.ndarray, duration: float,
                     friction: Friction) -> float:
    """Return the event-split integral, without the constant-velocity shortcut."""
    scale = float(np.sum(np.abs(rates))) + 1e-300
    law = law_of(friction)
    elements = reduce_body(start_lengths, rates)
    if elements is not None:
        force = SmallForce(*elements, law)
        cuts = [0.0] + force.events(duration) + [duration]
        return sum(_segment_small(force, a, b, scale) for a, b in zip(cuts[:-1], cuts[1:]))
    force = PiecewiseForce(start_lengths, rates, friction)
    cuts = np.concatenate([[0.0], force.events(duration), [duration]])
    return sum(_segment_integral(force, a, b, scale) for a, b in zip(cuts[:-1], cuts[1:]))


def integrate_samples(times, lengths, friction: Friction, x0: float = 0.0) -> np.ndarray:
    """x1 at every sample time for lengths (K, N) sampled at times (K,), linear between."""
    times = np.asarray(times, dtype=float)
    lengths = np.asarray(lengths, dtype=float)
    x = np.empty(len(times))
    x[0] = x0
    for k in range(1, len(times)):
        x[k] = x[k - 1] + integrate_interval(lengths[k - 1], lengths[k],
                                             times[k] - times[k - 1], friction)
    return x
