"""
Exact time integration of x1 over piecewise-linear length histories.

Between two setpoints every length moves linearly, so the rates are constant and the
breakpoints of F fixed (see balance.py). The interval is split at the times where the
root enters or leaves a breakpoint (each is where F(b -, s) or F(b +, s), linear in s,
crosses zero); on a stick u is the breakpoint and integrates exactly; on a piece u(s)
is the decreasing root of a quadratic whose coefficients are linear in s, smooth, and
is integrated by Gauss-Legendre to 1e-12 relative (exact where u is constant).
"""

import numpy as np

from .balance import piece_root, PiecewiseForce
from .friction import Friction

_NODES = {n: np.polynomial.legendre.leggauss(n) for n in (8, 16)}
_RELATIVE = 1e-14
_MAX_PARTS = 200


def _gauss(fun, a: float, b: float, n: int) -> float:
    x, w = _NODES[n]
    half = 0.5 * (b - a)
    return half * float(w @ fun(a + half * (x + 1.0)))


def _integrate_smooth(fun, a: float, b: float, scale: float) -> float:
    """
    Adaptive Gauss-Legendre (8 against 16 nodes), refining the worst part first.

    u(s) is analytic on a piece, so a few subdivisions reach 1e-14; the budget only
    guards against a pathological piece (then the best estimate is returned).
    """
    parts = [(a, b, _gauss(fun, a, b, 16), _gauss(fun, a, b, 8))]
    for _ in range(_MAX_PARTS):
        total = sum(p[2] for p in parts)
        errors = [abs(p[2] - p[3]) for p in parts]
        if sum(errors) <= _RELATIVE * max(abs(total), scale * (b - a)):
            return total
        lo, hi, _, _ = parts.pop(int(np.argmax(errors)))
        mid = 0.5 * (lo + hi)
        parts += [(lo, mid, _gauss(fun, lo, mid, 16), _gauss(fun, lo, mid, 8)),
                  (mid, hi, _gauss(fun, mid, hi, 16), _gauss(fun, mid, hi, 8))]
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


def _segment_integral(force: PiecewiseForce, start: float, stop: float, scale: float):
    """Integral of u over [start, stop], split where the state changes."""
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


def _value(coefficients, u):
    return (coefficients[0] * u + coefficients[1]) * u + coefficients[2]


def integrate_interval(start_lengths, end_lengths, duration: float,
                       friction: Friction) -> float:
    """Displacement of the left end x1 while the lengths move linearly over `duration`."""
    start_lengths = np.asarray(start_lengths, dtype=float)
    rates = (np.asarray(end_lengths, dtype=float) - start_lengths) / duration
    force = PiecewiseForce(start_lengths, rates, friction)
    scale = float(np.sum(np.abs(rates))) + 1e-300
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
