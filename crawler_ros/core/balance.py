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
The exact force balance (2.6) of an N-segment affine crawler.

Segment i occupies arc-lengths [a_i, a_i + l_i] with a_i = l_1 + ... + l_{i-1}; with
left-end velocity u its material velocity is linear along it, from u + V_i to
u + V_{i+1}, V_i = ldot_1 + ... + ldot_{i-1} (2.5). Its friction force is l_i phi_i(u),
phi_i the mean of f over that velocity range. Where the range straddles 0, phi_i is the
divided difference of the antiderivative of f; so the total force

    F(u) = sum_i l_i phi_i(u)

is non-increasing and piecewise quadratic in u, with breakpoints at u = -V_k where a
joint is at rest, and a jump at a rigid segment at rest (f is set-valued at v = 0).

Within one setpoint interval the rates are constant, so V and the breakpoints are fixed
and only the weights l_i(s) = l_i + s ldot_i move: F(u, s) = F0(u) + s F1(u).

Three ways to the same numbers. Rigid segments on one V act as one (their lengths add),
so a body with few moving segments (a square wave has two) reduces to a few elements,
handled in plain floats (SmallForce). Larger bodies are tabulated with numpy on the sorted
breakpoints (PiecewiseForce, for integration), or, for a single balance, the root is
bracketed by a histogram of the breakpoints (no sort: O(N) work). In every case the piece
that holds the root is then summed directly, element by element, so that rounding does not
accumulate across the body.
"""

import math
import threading

import numpy as np

from .friction import Friction

# Bodies of at most this many elements (moving segments plus rigid runs) use plain floats.
SMALL = 24


def law_of(friction: Friction):
    """Return (tau_minus, tau_plus, mu_minus, mu_plus) as floats."""
    return (friction.tau_minus, friction.tau_plus, friction.mu_minus, friction.mu_plus)


def free_side(law) -> int:
    """+1: no resistance to motion towards +x; -1: none towards -x; 0: both resist."""
    tm, tp, mm, mp = law
    return 1 if tp == mp == 0.0 else -1 if tm == mm == 0.0 else 0


# ----------------------------------------------------------------------------------------
# Reduction to elements: moving segments and runs of rigid ones
# ----------------------------------------------------------------------------------------


def reduce_body(lengths: np.ndarray, rates: np.ndarray):
    """
    Return the body as elements (w0, w1, lo, hi) in plain floats, or None if too many.

    An element has weight w0 + s w1 and material velocities u + [lo, hi]: a moving
    segment is one; a run of rigid segments is one at the V it rests on, its length the
    run's sum (lo = hi, w1 = 0). V is accumulated left to right, as np.cumsum does.
    """
    count = len(rates)
    if count <= SMALL:
        return _reduce_lists(lengths.tolist(), rates.tolist())
    if 2 * np.count_nonzero(rates) + 1 > SMALL:
        return None
    moving = np.flatnonzero(rates)
    moved = rates[moving]
    after = np.cumsum(moved).tolist()
    before = [0.0] + after[:-1]
    w0 = lengths[moving].tolist()
    w1 = moved.tolist()
    lo = [min(a, b) for a, b in zip(before, after)]
    hi = [max(a, b) for a, b in zip(before, after)]
    bounds = np.concatenate([[-1], moving, [count]])
    gaps = np.flatnonzero(np.diff(bounds) > 1)
    if len(gaps):
        rigid = lengths.copy()
        rigid[moving] = 0.0
        sums = np.add.reduceat(rigid, bounds[gaps] + 1).tolist()
        rest = [0.0] + after
        for run, total in zip(gaps.tolist(), sums):
            w0.append(total)
            w1.append(0.0)
            lo.append(rest[run])
            hi.append(rest[run])
    return w0, w1, lo, hi


def _reduce_lists(lengths, rates):
    w0, w1, lo, hi = [], [], [], []
    v, run = 0.0, None
    for length, rate in zip(lengths, rates):
        if rate == 0.0:
            run = length if run is None else run + length
            continue
        if run is not None:
            w0.append(run)
            w1.append(0.0)
            lo.append(v)
            hi.append(v)
            run = None
        after = v + rate
        w0.append(length)
        w1.append(rate)
        lo.append(min(v, after))
        hi.append(max(v, after))
        v = after
    if run is not None:
        w0.append(run)
        w1.append(0.0)
        lo.append(v)
        hi.append(v)
    return w0, w1, lo, hi


# ----------------------------------------------------------------------------------------
# Plain-float engine
# ----------------------------------------------------------------------------------------


class SmallForce:
    """
    F(u, s) on a few elements, in plain floats, tabulated on the distinct breakpoints.

    Piece k lies between breakpoints k - 1 and k (sorted, distinct); pieces 0 and m are
    unbounded. Element e is on its negative branch on pieces k <= first[e], straddles 0
    up to last[e] and is positive after: first and last are the ranks of -hi and -lo.
    """

    def __init__(self, w0, w1, lo, hi, law, weights: int = 2):
        tm, tp, mm, mp = law
        self.law = law
        self.free_side = free_side(law)
        self.weights = (w0, w1) if weights == 2 else (w0,)
        lows = [-h for h in hi]
        points = sorted(set(lows + [-v for v in lo]))
        rank = {p: j for j, p in enumerate(points)}
        self.points = points
        self.first = first = [rank[p] for p in lows]
        self.last = last = [rank[-v] for v in lo]
        # phi_e = a u^2 + b u + c: negative branch (0, -mm, nc), positive (0, -mp, pc),
        # straddling (ma, mb, mc) = [G+(u + hi) - G-(u + lo)] / (hi - lo), G(0) = 0
        nc = [tm - mm * 0.5 * (v + h) for v, h in zip(lo, hi)]
        pc = [-tp - mp * 0.5 * (v + h) for v, h in zip(lo, hi)]
        ma, mb, mc = [], [], []
        half = 0.5 * (mm - mp)
        for v, h in zip(lo, hi):
            if h > v:
                inv = 1.0 / (h - v)
                ma.append(half * inv)
                mb.append((-tp - tm - mp * h + mm * v) * inv)
                mc.append((-tp * h - tm * v - 0.5 * mp * h * h + 0.5 * mm * v * v) * inv)
            else:
                ma.append(0.0)
                mb.append(0.0)
                mc.append(0.0)
        self.nc, self.pc, self.ma, self.mb, self.mc = nc, pc, ma, mb, mc
        m = len(points)
        self.left, self.right = [], []
        jump = mm - mp
        for w in self.weights:
            sa, sb, sc = [0.0] * m, [0.0] * m, [0.0] * m
            for we, j, k, n_c, p_c, m_a, m_b, m_c in zip(w, first, last, nc, pc, ma, mb, mc):
                if we == 0.0:
                    continue
                if j == k:   # rigid: negative to positive at once
                    sb[j] += we * jump
                    sc[j] += we * (p_c - n_c)
                    continue
                sa[j] += we * m_a
                sb[j] += we * (m_b + mm)
                sc[j] += we * (m_c - n_c)
                sa[k] -= we * m_a
                sb[k] += we * (-mp - m_b)
                sc[k] += we * (p_c - m_c)
            total = math.fsum(w)
            a, b, c = 0.0, -mm * total, _dot(w, nc)
            left, right = [], []
            for p, da, db, dc in zip(points, sa, sb, sc):
                left.append((a * p + b) * p + c)
                a += da
                b += db
                c += dc
                right.append((a * p + b) * p + c)
            # the outer piece exactly: it decides free sides
            p = points[-1]
            right[-1] = (-mp * total) * p + _dot(w, pc)
            self.left.append(left)
            self.right.append(right)

    def locate(self, s: float = 0.0):
        """Where the root is at time s: ('stick', j) at breakpoint j or ('piece', k)."""
        if self.free_side:
            # F >= 0 (or <= 0) everywhere and 0 once every velocity is on the free side:
            # the least motion that balances is that extreme breakpoint, exactly
            return 'stick', (len(self.points) - 1 if self.free_side > 0 else 0)
        if len(self.weights) == 1:
            right, left = self.right[0], self.left[0]
            for j, value in enumerate(right):
                if value <= 0.0:
                    return ('stick', j) if left[j] >= 0.0 else ('piece', j)
            return 'piece', len(right)
        r0, r1 = self.right
        for j, value in enumerate(r0):
            if value + s * r1[j] <= 0.0:
                left = self.left[0][j] + s * self.left[1][j]
                return ('stick', j) if left >= 0.0 else ('piece', j)
        return 'piece', len(r0)

    def events(self, duration: float):
        """Return the times in (0, duration) where the root may enter or leave a breakpoint."""
        times = set()
        for f0, f1 in zip(self.left[0] + self.right[0], self.left[1] + self.right[1]):
            if f1 != 0.0:
                t = -f0 / f1
                if 0.0 < t < duration:
                    times.add(t)
        return sorted(times)

    def piece(self, k: int):
        """Coefficients (a, b, c) of F on piece k per weight set, summed directly."""
        tm, tp, mm, mp = self.law
        first, last = self.first, self.last
        out = []
        for w in self.weights:
            neg = pos = a = b = c = 0.0
            for e, we in enumerate(w):
                if k <= first[e]:
                    neg += we
                    c += we * self.nc[e]
                elif k > last[e]:
                    pos += we
                    c += we * self.pc[e]
                else:
                    a += we * self.ma[e]
                    b += we * self.mb[e]
                    c += we * self.mc[e]
            out.append((a, b - mm * neg - mp * pos, c))
        return out

    def piece_interval(self, k: int):
        points = self.points
        return (points[k - 1] if k > 0 else -math.inf,
                points[k] if k < len(points) else math.inf)

    def is_outer(self, k: int) -> bool:
        return k == 0 or k == len(self.points)


def _dot(w, values):
    total = 0.0
    for x, y in zip(w, values):
        total += x * y
    return total


def small_root(a: float, b: float, c: float, low: float, high: float, outer: bool) -> float:
    """Return the root of a u^2 + b u + c on [low, high] where F decreases (piece_root)."""
    if outer:
        u = -c / b if b < 0.0 else (low if high == math.inf else high)
    else:
        disc = math.sqrt(max(b * b - 4.0 * a * c, 0.0))
        if b <= 0.0:
            den = disc - b
            u = 2.0 * c / den if den != 0.0 else math.nan
        else:
            u = (-b - disc) / (2.0 * a) if a != 0.0 else math.nan
    if high != math.inf and (a * high + b) * high + c >= 0.0:
        u = high
    if low != -math.inf and (a * low + b) * low + c <= 0.0:
        u = low
    if u != u:
        return low   # F has one sign on a degenerate piece: an end check above decides
    return low if u < low else high if u > high else u


# ----------------------------------------------------------------------------------------
# numpy engine: the table on the sorted breakpoints
# ----------------------------------------------------------------------------------------


class PiecewiseForce:
    """
    F(u, s) = sum_i (l_i + s ldot_i) phi_i(u) for fixed rates ldot, tabulated.

    The N + 1 breakpoints -V_k are sorted (ties kept: a zero-length piece between equal
    breakpoints is harmless, the root there is the point itself); piece k lies between
    breakpoints k - 1 and k, so there are N + 2 pieces, the outer two unbounded.
    """

    def __init__(self, lengths, rates, friction: Friction, weights=None):
        self.friction = friction
        self.lengths = np.asarray(lengths, dtype=float)
        self.rates = np.asarray(rates, dtype=float)
        count = len(self.rates)
        offsets = np.zeros(count + 1)
        np.cumsum(self.rates, out=offsets[1:])
        order = np.argsort(-offsets, kind='stable')
        self.breakpoints = -offsets[order]
        rank = np.empty(count + 1, dtype=np.intp)
        rank[order] = np.arange(count + 1)
        # segment i: negative branch on pieces <= first_i, straddling 0 up to last_i,
        # positive branch after
        self.first = np.minimum(rank[:-1], rank[1:])
        self.last = np.maximum(rank[:-1], rank[1:])
        self.coef = _branch_coefficients(np.minimum(offsets[:-1], offsets[1:]),
                                         np.maximum(offsets[:-1], offsets[1:]), friction)
        self.weights = (self.lengths, self.rates) if weights is None else weights
        self.free_side = free_side(law_of(friction))
        self._tabulate()

    def _tabulate(self):
        """Coefficients of F on every piece per weight set, and F(b_k -), F(b_k +)."""
        pieces = len(self.breakpoints) + 1
        neg, mid, pos = self.coef
        index = np.concatenate([self.first + 1, self.last + 1])
        steps = np.concatenate([mid - neg, pos - mid])
        b = self.breakpoints
        self.table, self.left, self.right = [], [], []
        for weights in self.weights:
            both = np.concatenate([weights, weights])
            table = np.empty((pieces, 3))
            for c in range(3):
                table[:, c] = np.bincount(index, both * steps[:, c], pieces + 1)[:pieces]
            np.cumsum(table, axis=0, out=table)
            table += weights @ neg
            table[-1] = weights @ pos  # the outer pieces exactly: they decide free sides
            self.table.append(table)
            self.left.append(_poly(table[:-1], b))    # F(b_k -) = piece k at b_k
            self.right.append(_poly(table[1:], b))    # F(b_k +) = piece k+1 at b_k

    def piece(self, k: int):
        """Coefficients (a, b, c) of F on piece k per weight set, summed directly."""
        neg, mid, pos = self.coef
        chosen = np.where((k <= self.first)[:, None], neg,
                          np.where((k > self.last)[:, None], pos, mid))
        return tuple(weights @ chosen for weights in self.weights)

    def locate(self, s: float = 0.0):
        """Where the root is at time s: ('stick', j) at breakpoint j or ('piece', k)."""
        if self.free_side:
            return 'stick', (len(self.breakpoints) - 1 if self.free_side > 0 else 0)
        if len(self.weights) == 1:
            left, right = self.left[0], self.right[0]
        else:
            left = self.left[0] + s * self.left[1]
            right = self.right[0] + s * self.right[1]
        below = right <= 0.0
        j = int(np.argmax(below))
        if not below[j]:
            return 'piece', len(self.breakpoints)
        return ('stick', j) if left[j] >= 0.0 else ('piece', j)

    def events(self, duration: float) -> np.ndarray:
        """Return the times in (0, duration) where the root may enter or leave a breakpoint."""
        with np.errstate(divide='ignore', invalid='ignore'):
            times = np.concatenate([-self.left[0] / self.left[1],
                                    -self.right[0] / self.right[1]])
        return np.unique(times[(times > 0.0) & (times < duration)])

    def piece_interval(self, k: int):
        b = self.breakpoints
        return (b[k - 1] if k > 0 else -np.inf, b[k] if k < len(b) else np.inf)

    def is_outer(self, k: int) -> bool:
        return k == 0 or k == len(self.breakpoints)


def _branch_coefficients(lo, hi, friction: Friction):
    """Coefficients (a, b, c) of phi_i = a u^2 + b u + c on its three branches."""
    tm, tp, mm, mp = law_of(friction)
    middle = 0.5 * (lo + hi)
    zeros = np.zeros_like(lo)
    neg = np.stack([zeros, zeros - mm, tm - mm * middle], axis=1)
    pos = np.stack([zeros, zeros - mp, -tp - mp * middle], axis=1)
    width = hi - lo
    rigid = width == 0.0
    inv = np.where(rigid, 0.0, 1.0 / np.where(rigid, 1.0, width))
    # [G+(u + hi) - G-(u + lo)] / (hi - lo), G the antiderivative of f with G(0) = 0
    mid = np.stack([0.5 * (mm - mp) * inv,
                    (-tp - tm - mp * hi + mm * lo) * inv,
                    (-tp * hi - tm * lo - 0.5 * mp * hi * hi + 0.5 * mm * lo * lo) * inv],
                   axis=1)
    return neg, mid, pos


def _poly(coefficients, u):
    coefficients = np.asarray(coefficients)
    return (coefficients[..., 0] * u + coefficients[..., 1]) * u + coefficients[..., 2]


def decreasing_root(a, b, c):
    """Return the root of a u^2 + b u + c where it decreases, in a stable form."""
    disc = np.sqrt(np.maximum(b * b - 4.0 * a * c, 0.0))
    with np.errstate(divide='ignore', invalid='ignore'):
        return np.where(b <= 0.0, 2.0 * c / (disc - b), (-b - disc) / (2.0 * a))


def piece_root(force, k: int, s, coefficients=None):
    """
    Root u(s) on piece k (s scalar or array), kept inside the piece.

    If F already has its sign at an end of the piece (the root is that end: a free
    side of the law makes F vanish from there on) the end is returned.
    """
    f0, f1 = coefficients if coefficients is not None else force.piece(k)
    s = np.asarray(s, dtype=float)
    a, b, c = (f0[i] + s * f1[i] for i in range(3))
    low, high = force.piece_interval(k)
    with np.errstate(divide='ignore', invalid='ignore'):
        if force.is_outer(k):
            u = np.where(b < 0.0, -c / np.where(b < 0.0, b, 1.0), low if k else high)
        else:
            u = decreasing_root(a, b, c)
    if np.isfinite(high):
        u = np.where((a * high + b) * high + c >= 0.0, high, u)
    if np.isfinite(low):
        u = np.where((a * low + b) * low + c <= 0.0, low, u)
    return np.clip(u, low, high)


# ----------------------------------------------------------------------------------------
# One balance
# ----------------------------------------------------------------------------------------


def single_velocity(rate: float, law) -> float:
    """
    Return u for one segment at length rate `rate` (any length): the breather of (3.2).

    The material velocity runs linearly over [u, u + rate]; unless a side of the law is
    free the root lies inside the straddling piece, where F / l = a u^2 + b u + c times
    1 / |rate| with b <= 0, so the stable root is 2c / (disc - b).
    """
    if rate == 0.0:
        return 0.0
    tm, tp, mm, mp = law
    lo, hi = (0.0, rate) if rate > 0.0 else (rate, 0.0)
    if tp == mp == 0.0:
        return -lo
    if tm == mm == 0.0:
        return -hi
    b = -tp - tm - mp * hi + mm * lo
    c = -tp * hi - tm * lo + 0.5 * (mm * lo * lo - mp * hi * hi)
    # b^2 - 2 (mu_- - mu_+) c expanded so that no term cancels (one of lo, hi is 0):
    # a sum of non-negative terms, exact to rounding even for mu_- << mu_+
    if rate > 0.0:
        square = (tp + tm) ** 2 + 2.0 * tm * mp * hi - 2.0 * mm * c
    else:
        square = (tp + tm) ** 2 - 2.0 * tp * mm * lo + 2.0 * mp * c
    denominator = math.sqrt(max(square, 0.0)) - b
    if denominator == 0.0:
        return -0.5 * (lo + hi)  # the drag underflows at this rate: u is below resolution
    u = 2.0 * c / denominator
    return -hi if u < -hi else -lo if u > -lo else u


def solve_velocity(lengths, rates, friction: Friction) -> float:
    """
    Return the left-end velocity u = x1dot with 0 in F(u), in closed form (2.6).

    Where a side of the law is frictionless the zero set of F is a half-line; the
    velocity then is its finite end (the least motion that balances).
    """
    lengths = np.asarray(lengths, dtype=float)
    rates = np.asarray(rates, dtype=float)
    law = law_of(friction)
    if lengths.shape == (1,):
        return single_velocity(float(rates[0]), law)
    side = free_side(law)
    if side:
        # the extreme breakpoint -V_k: every velocity on the free side, exactly
        offsets = np.cumsum(rates)
        extreme = min(0.0, float(offsets.min())) if side > 0 else max(
            0.0, float(offsets.max()))
        return -extreme if extreme != 0.0 else 0.0
    elements = reduce_body(lengths, rates)
    if elements is not None:
        u = _solve_small(elements, law)
        risky = _small_ill_conditioned(elements)
    else:
        u = _solve_binned(lengths, rates, law)
        risky = _ill_conditioned(rates)
    return _verified(lengths, rates, friction, u) if risky else u


# A segment rate this small against the largest velocity offset makes the fast paths'
# polynomials (written in absolute u) lose digits near its breakpoints: the answer is then
# checked the stable way (a cheap proxy for the closest pair of breakpoints, no sort).
ILL_CONDITIONED = 1e-6


# The binned path sums the straddling piece directly, which tolerates more: bodies of
# thousands of random rates hold rates 1e-6 of the largest offset by chance alone.
ILL_CONDITIONED_LARGE = 1e-9


def _ill_conditioned(rates) -> bool:
    magnitudes = np.abs(rates)
    smallest = float(np.min(magnitudes, where=magnitudes > 0.0, initial=np.inf))
    scale = float(np.abs(np.cumsum(rates)).max(initial=0.0))
    return smallest < ILL_CONDITIONED_LARGE * scale


def _small_ill_conditioned(elements) -> bool:
    _, w1, lo, hi = elements
    moving = [abs(rate) for rate in w1 if rate]
    if not moving:
        return False
    scale = max(max(map(abs, lo)), max(map(abs, hi)))
    return min(moving) < ILL_CONDITIONED * max(scale, max(moving))


def _verified(lengths, rates, friction: Friction, u: float) -> float:
    """Return u if 0 is in F(u) by `force_bounds`, else the root found by bisection on it."""
    offsets = np.concatenate([[0.0], np.cumsum(rates)])
    # rounding tolerance: 1e-12 of the friction's size near v, tau + mu (|v| + |V|) per
    # length, summed; linear in |v|, so its two coefficients are summed once
    drag = friction.mu_minus + friction.mu_plus
    fixed = float(lengths @ (friction.tau_minus + friction.tau_plus
                             + drag * (np.abs(offsets[:-1]) + np.abs(offsets[1:]))))
    moving = drag * float(lengths.sum())

    def balance(v):
        lower, upper = force_bounds(lengths, rates, friction, v)
        tolerance = 1e-12 * (fixed + moving * abs(v))
        return -1 if upper < -tolerance else 1 if lower > tolerance else 0
    if balance(u) == 0:
        return u
    low, high = -float(offsets.max()), -float(offsets.min())   # F(low) >= 0 >= F(high)
    for _ in range(200):
        middle = 0.5 * (low + high)
        if middle in (low, high):
            break
        side = balance(middle)
        if side == 0:
            return middle
        low, high = (middle, high) if side > 0 else (low, middle)
    return 0.5 * (low + high)


def _solve_small(elements, law) -> float:
    """
    One balance on a few elements: bisect the sorted breakpoints on F(b +) <= 0.

    F(b -) and F(b +) are summed directly, element by element (they differ only by the
    rigid elements at rest at b); the root's piece is then summed directly too.
    """
    w0, _, lo, hi = elements
    tm, tp, mm, mp = law
    points = sorted(set([-h for h in hi] + [-v for v in lo]))
    half = 0.5 * (mm - mp)
    rows = []
    for w, v, h in zip(w0, lo, hi):
        middle = 0.5 * (v + h)
        if h > v:
            inv = w / (h - v)
            rows.append((w, v, h, w * (tm - mm * middle), w * (-tp - mp * middle),
                         half * inv, (-tp - tm - mp * h + mm * v) * inv,
                         (-tp * h - tm * v - 0.5 * mp * h * h + 0.5 * mm * v * v) * inv))
        else:
            rows.append((w, v, h, w * (tm - mm * middle), w * (-tp - mp * middle),
                         0.0, 0.0, 0.0))

    def force(u, plus):
        total = 0.0
        for w, v, h, n_c, p_c, a, b, c in rows:
            if u + h < 0.0 or (u + h == 0.0 and (v < h or not plus)):
                total += n_c - w * mm * u
            elif u + v >= 0.0:
                total += p_c - w * mp * u
            else:
                total += (a * u + b) * u + c
        return total

    first, last = 0, len(points)
    while first < last:
        j = (first + last) // 2
        if force(points[j], True) <= 0.0:
            last = j
        else:
            first = j + 1
    if first < len(points) and force(points[first], False) >= 0.0:
        return points[first]
    low = points[first - 1] if first > 0 else -math.inf
    high = points[first] if first < len(points) else math.inf
    neg = pos = a = b = c = 0.0
    for w, v, h, n_c, p_c, m_a, m_b, m_c in rows:
        if h <= -high:
            neg += w
            c += n_c
        elif v >= -low:
            pos += w
            c += p_c
        else:
            a += m_a
            b += m_b
            c += m_c
    return small_root(a, b - mm * neg - mp * pos, c, low, high,
                      first == 0 or first == len(points))


def _solve_table(lengths, rates, friction: Friction) -> float:
    """One balance on the full sorted table (the reference the faster paths must equal)."""
    force = PiecewiseForce(lengths, rates, friction, weights=(lengths,))
    where, index = force.locate()
    if where == 'stick':
        return float(force.breakpoints[index])
    coefficients = force.piece(index)[0]
    return float(piece_root(force, index, 0.0, (coefficients, np.zeros(3))))


def _solve_binned(lengths, rates, law) -> float:
    """
    One balance in O(N): bracket the root with a histogram of the breakpoints, no sort.

    Written through the antiderivative G of f, F(u) = sum_k d_k G(u + V_k) + sum over
    rigid segments of l_i f(u + V_i), d_k = q_{k-1} - q_k, q_i = l_i / ldot_i: each
    breakpoint carries three moments, and F at the edges of the bins is the cumulative
    sum of the bins' moments. This form cancels (q is large where ldot is small), so it
    only brackets: the root is then found on the piece summed directly, and a decision
    closer to zero than the form's rounding is checked the direct way too.
    """
    tm, tp, mm, mp = law
    count = len(lengths)
    rows, index = _workspace(count)
    offsets = rows[0]
    offsets[0] = 0.0
    np.cumsum(rates, out=offsets[1:])
    low_v, high_v = float(offsets.min()), float(offsets.max())
    bins = count // 8 + 1
    width = (high_v - low_v) / bins
    if not width > 0.0:
        return _solve_table(lengths, rates, Friction(*law))
    rigid = rows[1, :-1]
    np.equal(rates, 0.0, out=rigid)
    held = rows[2]
    np.multiply(lengths, rigid, out=held[:-1])
    held[-1] = 0.0
    rigid += rates
    q = rows[3, :-1]
    np.subtract(lengths, held[:-1], out=q)
    q /= rigid                           # l / ldot, 0 on rigid segments
    d = rows[4]
    d[0] = -q[0]
    np.subtract(q[:-1], q[1:], out=d[1:-1])
    d[-1] = q[-1]
    dv = rows[5]
    np.multiply(d, offsets, out=dv)
    second = rows[6]
    np.add(dv, held, out=second)
    dv *= 0.5
    dv += held
    third = np.multiply(offsets, dv, out=dv)
    viscous = mm != mp                   # else the third moment only enters as a total
    moments = (d, second, third) if viscous else (d, second)
    total_3 = 0.0 if viscous else float(third.sum())
    # bin of breakpoint -V_k from the lowest breakpoint -high_v (the lowest-V point may
    # round into bin `bins`: one bin more holds it)
    position = rows[7]
    np.subtract(high_v, offsets, out=position)
    position *= 1.0 / width
    np.copyto(index, position, casting='unsafe')     # truncation, as astype(intp)
    cumulative = np.zeros((len(moments), bins + 2))
    for row, weights in enumerate(moments):
        np.cumsum(np.bincount(index, weights, bins + 1), out=cumulative[row, 1:])
    totals = cumulative[:, -1].tolist() + ([] if viscous else [total_3])
    force = _GForm(totals, law)
    # F at edge j has the bins below it on the positive side; find the first edge <= 0
    first, last = 0, bins + 2
    while first < last:
        j = (first + last) // 2
        if force(-high_v + width * j, cumulative[:, j]) <= 0.0:
            last = j
        else:
            first = j + 1
    chosen = min(max(first - 1, 0), bins)
    members = np.flatnonzero(index == chosen)
    base = cumulative[:, chosen].tolist()
    if not len(members):
        # an empty bin: the root lies between the bins' neighbours
        b = np.negative(offsets, out=rows[13])
        scratch = rows[14]
        np.copyto(scratch, b)
        np.putmask(scratch, index >= chosen, -np.inf)
        low = float(scratch.max())
        np.copyto(scratch, b)
        np.putmask(scratch, index <= chosen, np.inf)
        high = float(scratch.min())
        return _walk(lengths, rates, offsets, law, low, high)
    points = (-offsets[members]).tolist()
    columns = list(zip(*[row[members].tolist() for row in moments]))
    ranked = sorted(range(len(points)), key=points.__getitem__)
    running = list(base)
    previous = None
    k = 0
    while k < len(ranked):
        value = points[ranked[k]]
        before = list(running)
        # tied breakpoints: F(b-) before the first of the group, F(b+) after the last
        while k < len(ranked) and points[ranked[k]] == value:
            for row, x in enumerate(columns[ranked[k]]):
                running[row] += x
            k += 1
        plus = force(value, running)
        if plus <= 0.0:
            minus = force(value, before)
            if minus >= 0.0:
                margin = min(abs(plus), abs(minus))
                reach = abs(value) + max(-low_v, high_v)
                d_sum = 2.0 * float(np.abs(q, out=rows[15, :-1]).sum())
                if margin > force.error(d_sum, float(held.sum()), reach):
                    return value
                return _walk(lengths, rates, offsets, law, value, value)
            low = previous if previous is not None else _neighbour(offsets, value, -1)
            return _walk(lengths, rates, offsets, law, low, value)
        previous = value
    return _walk(lengths, rates, offsets, law, previous, _neighbour(offsets, previous, +1))


class _GForm:
    """
    F(u) through the moments of the breakpoints below u (the positive side).

    F(u) = T1 g1 + T2 g2 - mu_- T3 + P1 D1 + P2 D2 + (mu_- - mu_+) P3, with the totals T,
    the partial sums P, g the negative branch and D the change to the positive one.
    """

    def __init__(self, totals, law):
        self.totals = totals
        self.law = law

    def __call__(self, u, partial):
        tm, tp, mm, mp = self.law
        t1, t2, t3 = self.totals
        tau, dmu = tm + tp, mp - mm
        value = (t1 * (tm * u - 0.5 * mm * u * u) + t2 * (tm - mm * u) - mm * t3
                 + partial[0] * (-tau * u - 0.5 * dmu * u * u) + partial[1] * (-tau - dmu * u))
        if len(partial) > 2:
            value -= dmu * partial[2]
        return float(value)

    def error(self, d_sum: float, rigid_sum: float, reach: float) -> float:
        """Return a bound on the rounding of the form at |u| + |V| <= reach."""
        tm, tp, mm, mp = self.law
        tau, mu = tm + tp, mm + mp
        return 1e-12 * (d_sum * (tau * reach + mu * reach * reach)
                        + rigid_sum * (tau + 2.0 * mu * reach))


def _workspace(count: int):
    """
    Per-thread scratch rows for one balance on count segments, kept between calls.

    Fresh arrays of this size come from pages the allocator has just given back, and
    faulting them in costs as much as the arithmetic; every row is written before it is
    read, so results do not depend on what a previous call left.
    """
    space = getattr(_LOCAL, 'space', None)
    if space is None or space[0].shape[1] != count + 1:
        space = (np.empty((_ROWS, count + 1)), np.empty(count + 1, dtype=np.intp))
        if count < _KEEP:
            _LOCAL.space = space
    return space


_LOCAL = threading.local()
_ROWS = 16
_KEEP = 1 << 17     # larger bodies allocate afresh rather than pin 16 rows of them


def _neighbour(offsets, point: float, side: int) -> float:
    """Return the nearest breakpoint -V_k strictly below (side -1) or above (+1) point."""
    rows, _ = _workspace(len(offsets) - 1)
    b = np.negative(offsets, out=rows[13])
    scratch = rows[14]
    np.copyto(scratch, b)
    if side < 0:
        np.putmask(scratch, b >= point, -np.inf)
        return float(scratch.max())
    np.putmask(scratch, b <= point, np.inf)
    return float(scratch.min())


def _direct(lengths, offsets, law, low: float, high: float):
    """Coefficients (a, b, c) of F on the piece (low, high), summed segment by segment."""
    tm, tp, mm, mp = law
    rows, _ = _workspace(len(lengths))
    # negative branch: every velocity <= 0 on the piece; positive: every one >= 0
    at_or_below = offsets <= -high
    negative = rows[10, :-1]
    np.logical_and(at_or_below[:-1], at_or_below[1:], out=negative)
    at_or_above = offsets >= -low
    positive = rows[11, :-1]
    np.logical_and(at_or_above[:-1], at_or_above[1:], out=positive)
    weighted = rows[8:10, :-1]
    weighted[0] = lengths
    np.add(offsets[:-1], offsets[1:], out=weighted[1])
    weighted[1] *= lengths
    w_neg, m_neg = weighted @ negative
    w_pos, m_pos = weighted @ positive
    b = -mm * w_neg - mp * w_pos
    c = tm * w_neg - 0.5 * mm * m_neg - tp * w_pos - 0.5 * mp * m_pos
    a = 0.0
    negative += positive
    straddle = np.flatnonzero(negative == 0.0)
    # the few segments straddling 0 on the piece, in plain floats
    for w, v0, v1 in zip(lengths[straddle].tolist(), offsets[straddle].tolist(),
                         offsets[straddle + 1].tolist()):
        lo, hi = (v0, v1) if v0 < v1 else (v1, v0)
        weight = w / (hi - lo)
        a += 0.5 * (mm - mp) * weight
        b += weight * (-tp - tm - mp * hi + mm * lo)
        c += weight * (-tp * hi - tm * lo - 0.5 * mp * hi * hi + 0.5 * mm * lo * lo)
    return a, b, c


def _walk(lengths, rates, offsets, law, low: float, high: float) -> float:
    """
    Find the root on the piece (low, high), checked the direct way; step across.

    low == high asks whether that breakpoint holds the root (a stick); if the piece's
    own sum shows the root past one of its ends, the search moves on across that end.
    """
    for _ in range(8):
        if low == high:
            below = _neighbour(offsets, low, -1)
            above = _neighbour(offsets, low, +1)
            a, b, c = _direct(lengths, offsets, law, below, low)
            if (a * low + b) * low + c < 0.0:
                low, high = below, low
                continue
            a, b, c = _direct(lengths, offsets, law, low, above)
            if (a * low + b) * low + c > 0.0:
                low, high = low, above
                continue
            return low
        a, b, c = _direct(lengths, offsets, law, low, high)
        if high != math.inf and (a * high + b) * high + c > 0.0:
            low = high   # the root is at or past the upper end
            continue
        if low != -math.inf and (a * low + b) * low + c < 0.0:
            high = low
            continue
        return small_root(a, b, c, low, high, low == -math.inf or high == math.inf)
    return _solve_table(lengths, rates, Friction(*law))


def force_bounds(lengths, rates, friction: Friction, u: float):
    """(F(u+), F(u-)), summed segment by segment in a stable form: 0 in F(u) iff lo<=0<=hi."""
    lengths = np.asarray(lengths, dtype=float)
    offsets = np.concatenate([[0.0], np.cumsum(np.asarray(rates, dtype=float))])
    v_low = u + np.minimum(offsets[:-1], offsets[1:])
    v_high = u + np.maximum(offsets[:-1], offsets[1:])
    tm, tp, mm, mp = (friction.tau_minus, friction.tau_plus,
                      friction.mu_minus, friction.mu_plus)
    width = v_high - v_low
    negative = np.clip(np.where(width > 0.0, -v_low / np.where(width > 0, width, 1.0), 0.0),
                       0.0, 1.0)
    mean_neg = tm - mm * 0.5 * (np.minimum(v_low, 0.0) + np.minimum(v_high, 0.0))
    mean_pos = -tp - mp * 0.5 * (np.maximum(v_low, 0.0) + np.maximum(v_high, 0.0))
    phi = negative * mean_neg + (1.0 - negative) * mean_pos
    rigid_low = (width == 0.0) & (v_low < 0.0)
    phi = np.where(rigid_low, mean_neg, phi)
    at_rest = (width == 0.0) & (v_low == 0.0)
    upper = np.where(at_rest, tm, phi)
    lower = np.where(at_rest, -tp, phi)
    return float(lengths @ lower), float(lengths @ upper)
