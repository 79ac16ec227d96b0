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
The one physics kernel: the force balance (2.6) and its exact integration, compiled.

One body is one row of the batch: `integrate_rows` runs every interval, of one crawler or
of B crawlers, through `_interval`, and `solve` runs a single balance through the same
`_locate`. Units: lengths [m], rates [m/s], durations [s], velocities [m/s], laws
(tau_minus, tau_plus, mu_minus, mu_plus) [N/m, N/m, N s/m^2, N s/m^2].

The body. Segment i occupies arc-lengths [a_i, a_i + l_i]; with left-end velocity u its
material velocity runs linearly from u + V_i to u + V_{i+1}, V_i = ldot_1 + ... +
ldot_{i-1} (2.5). Its force is l_i phi_i(u), phi_i the mean of f (2.1) over [u + lo_i,
u + hi_i]: on the negative branch (every velocity <= 0) phi = nc - mu_- u, on the
positive one phi = pc - mu_+ u, and where the range straddles 0, phi = ma u^2 + mb u + mc,
the divided difference of the antiderivative G of f (G(0) = 0). So

    F(u, s) = sum_e (w0_e + s w1_e) phi_e(u)

is non-increasing and piecewise quadratic in u, with breakpoints -hi_e, -lo_e, and a jump
at a rigid element at rest (f is set-valued at v = 0). Within a setpoint interval the
rates are fixed, s is the time from its start, and only the weights move. Runs of rigid
segments on one V act as one element (their lengths add): a square wave's body of N
segments is a few elements.

The root. `_locate` finds the piece (or the stick) that holds it, one of two ways. Up to
SMALL elements it walks (`_walk`): from where the mean velocity is 0, Newton steps over
the pieces, each a full pass that sums the two pieces beside the current point element by
element, two or three passes on a body of ten. Beyond, it bisects on the breakpoints
themselves (`_bisect`, no sort): the pivot is a breakpoint of the middle element still
active; F(p -) and F(p +) are the aggregates of the elements already off the bracket plus
a direct sum over the active ones; elements that leave the bracket are added to the
aggregates of their branch. That is O(N) expected work, where a walk would take O(N) per
step. Either way the root's piece is summed element by element, never by running sums
across the body (which cancel).

The code. A pass over the elements (`_sides`) loads every value and selects, and is
compiled with its sums in any order (jit.vectorized), so that it runs four elements at a
time. The row loops see their scratch through views that own nothing (jit.unowned): numba
counts references to an owning array at every inlined call, atomically.

The integral. An interval is split where the state (a stick at a breakpoint, or a piece)
changes: F at the stick's two sides, or at the piece's ends, is linear in s, so its zero
crossings are the cuts. On a stick u is the breakpoint; on a piece u(s) is smooth and is
integrated by Gauss-Legendre, 4 nodes against 2, then 8 against 4 and, if that misses
1e-14 relative, adaptively 16 against 8.
"""

import math
import sys
from typing import Sequence, Tuple

import numpy as np
import numpy.typing as npt

from .arrays import FloatArray, IndexArray
from .jit import fmax, fmin, inline, njit, unowned, vectorized

# (total0, total1, weighted0, weighted1) and (smallest, largest, lowest, highest) of elements
Four = Tuple[float, float, float, float]

# A body of at most this many elements is a few: its root is walked to, not bisected,
# and its conditioning is checked at the tighter threshold (ILL_CONDITIONED; larger ones
# at ILL_CONDITIONED_LARGE).
SMALL = 24

# A moving rate this small against the largest velocity offset makes the polynomials
# (written in absolute u) lose digits near its breakpoints: the balance is then checked
# the stable way (`_bounds`) and bisected on it if it fails. Large random bodies hold
# rates 1e-6 of the largest offset by chance alone, hence the second threshold.
ILL_CONDITIONED = 1e-6
ILL_CONDITIONED_LARGE = 1e-9

NOISE = 8 * 2.220446049250313e-16    # of the body's length: a length change below it is 0
RELATIVE = 1e-14        # the quadrature's target, relative to max(|integral|, scale * T)
MAX_PARTS = 200         # the adaptive rule's budget of subdivisions per piece


def _rule(nodes: int):
    """Return Gauss-Legendre nodes and weights as tuples: constants to numba, not arrays."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    return tuple(float(v) for v in x), tuple(float(v) for v in w)


_X16, _W16 = _rule(16)
_X8, _W8 = _rule(8)
_X4, _W4 = _rule(4)
_X2, _W2 = _rule(2)


# ----------------------------------------------------------------------------------------
# The law and one element
# ----------------------------------------------------------------------------------------


@inline
def free_side(tm: float, tp: float, mm: float, mp: float) -> int:
    """+1: no resistance to motion towards +x; -1: none towards -x; 0: both resist."""
    if tp == 0.0 and mp == 0.0:
        return 1
    if tm == 0.0 and mm == 0.0:
        return -1
    return 0


@inline
def coefficients(lo: float, hi: float, tm: float, tp: float, mm: float,
                 mp: float) -> Tuple[float, float, float, float, float]:
    """
    Return phi's branches on velocities u + [lo, hi]: nc, pc, (ma, mb, mc).

    Negative branch nc - mu_- u, positive pc - mu_+ u, straddling ma u^2 + mb u + mc =
    [G+(u + hi) - G-(u + lo)] / (hi - lo) (0, 0, 0 on a rigid element, lo = hi).
    """
    middle = 0.5 * (lo + hi)
    nc = tm - mm * middle
    pc = -tp - mp * middle
    if hi > lo:
        inv = 1.0 / (hi - lo)
        return (nc, pc, 0.5 * (mm - mp) * inv, (-tp - tm - mp * hi + mm * lo) * inv,
                (-tp * hi - tm * lo - 0.5 * mp * hi * hi + 0.5 * mm * lo * lo) * inv)
    return nc, pc, 0.0, 0.0, 0.0


@inline
def root(a: float, b: float, c: float, square: float, low: float, high: float, outer: bool,
         ends: bool) -> float:
    """
    Return the root of F = a u^2 + b u + c on [low, high], where F decreases.

    square is the discriminant b^2 - 4ac (the caller may have a form that does not
    cancel); outer: the piece is unbounded (F is linear there). With `ends`, if F
    already has its sign at an end the end is returned (the root formula may cancel
    there; a caller with a stable square passes False and the root is only clamped).
    """
    if outer:
        if b < 0.0:
            u = -c / b
        else:
            u = low if high == math.inf else high
    else:
        disc = math.sqrt(max(square, 0.0))
        if b <= 0.0:
            den = disc - b
            u = 2.0 * c / den if den != 0.0 else math.nan
        else:
            u = (-b - disc) / (2.0 * a) if a != 0.0 else math.nan
    if ends and high != math.inf and (a * high + b) * high + c >= 0.0:
        u = high
    if ends and low != -math.inf and (a * low + b) * low + c <= 0.0:
        u = low
    if u != u:
        return low   # F has one sign on a degenerate piece: an end check above decides
    return low if u < low else high if u > high else u


@njit
def single_velocity(rate: float, tm: float, tp: float, mm: float, mp: float) -> float:
    """
    Return u for one segment at length rate `rate` [m/s] (any length): the breather (3.2).

    The material velocity runs over [u, u + rate]; unless a side of the law is free the
    root lies on the straddling piece, F / l = (a u^2 + b u + c) / |rate|, whose
    discriminant is expanded so that no term cancels (Table 1, (3.10)).
    """
    if rate == 0.0:
        return 0.0
    lo, hi = (0.0, rate) if rate > 0.0 else (rate, 0.0)
    if tp == 0.0 and mp == 0.0:
        return -lo
    if tm == 0.0 and mm == 0.0:
        return -hi
    b = -tp - tm - mp * hi + mm * lo
    c = -tp * hi - tm * lo + 0.5 * (mm * lo * lo - mp * hi * hi)
    # b^2 - 2 (mu_- - mu_+) c with one of lo, hi zero: a sum of non-negative terms
    if rate > 0.0:
        square = (tp + tm) ** 2 + 2.0 * tm * mp * hi - 2.0 * mm * c
    else:
        square = (tp + tm) ** 2 - 2.0 * tp * mm * lo + 2.0 * mp * c
    if math.sqrt(max(square, 0.0)) - b == 0.0:
        return -0.5 * (lo + hi)  # the drag underflows at this rate: u is below resolution
    return root(0.5 * (mm - mp), b, c, square, -hi, -lo, False, False)


# ----------------------------------------------------------------------------------------
# The body as elements
# ----------------------------------------------------------------------------------------


@njit
def workspace(count: int) -> Tuple[FloatArray, IndexArray]:
    """
    Scratch for bodies of up to `count` segments: floats (9, count), ints (2, count).

    Float rows W0, W1: weight [m] and its rate [m/s]; LO, HI: velocity offsets [m/s]; NC,
    PC, MA, MB, MC: phi's branches (`coefficients`). Int rows ACTIVE, ASIDE: indices of
    the elements still on the bracket, and of those set aside while a pivot is evaluated.
    """
    size = max(count, 1)
    return np.empty((9, size)), np.empty((2, size), dtype=np.intp)


# The workspace's rows: (floats, ints); two arrays, not eleven, because every array that
# a call passes costs a reference count on the way in and out.
W0, W1, LO, HI, NC, PC, MA, MB, MC = range(9)
ACTIVE, ASIDE = 0, 1


@inline
def elements(lengths: FloatArray, rates: FloatArray, tm: float, tp: float, mm: float,
             mp: float, f: FloatArray) -> Tuple[int, Four, Four]:
    """
    Fill the workspace's floats f with the body's elements; return (count, mean, spread).

    A moving segment is one element; a run of rigid ones is one at the V it rests on,
    its weight the run's length (lo = hi, w1 = 0). V accumulates left to right. mean:
    the weights and the weighted mid-range offsets summed, per weight set (sum w0, sum
    w1, sum w0 mid, sum w1 mid), from which `_walk` starts (a few elements only; zeros
    for more). spread: the least and the largest |rate| of a moving segment, the lowest
    and the highest V, for `_ill_conditioned` (in this pass, where they cost nothing).
    """
    m = 0
    v = 0.0
    run = -1.0
    smallest, largest, lowest, highest = math.inf, 0.0, 0.0, 0.0
    for i in range(len(rates)):
        rate = rates[i]
        if rate == 0.0:
            run = lengths[i] if run < 0.0 else run + lengths[i]
            continue
        if run >= 0.0:
            f[W0, m], f[W1, m], f[LO, m], f[HI, m] = run, 0.0, v, v
            m += 1
            run = -1.0
        after = v + rate
        smallest = min(smallest, abs(rate))
        largest = max(largest, abs(rate))
        lowest = min(lowest, after)
        highest = max(highest, after)
        f[W0, m], f[W1, m] = lengths[i], rate
        f[LO, m], f[HI, m] = min(v, after), max(v, after)
        m += 1
        v = after
    if run >= 0.0:
        f[W0, m], f[W1, m], f[LO, m], f[HI, m] = run, 0.0, v, v
        m += 1
    total0 = total1 = weighted0 = weighted1 = 0.0
    for e in range(m):
        nc, pc, ma, mb, mc = coefficients(f[LO, e], f[HI, e], tm, tp, mm, mp)
        f[NC, e], f[PC, e], f[MA, e], f[MB, e], f[MC, e] = nc, pc, ma, mb, mc
        if m <= SMALL:
            middle = 0.5 * (f[LO, e] + f[HI, e])
            total0 += f[W0, e]
            total1 += f[W1, e]
            weighted0 += f[W0, e] * middle
            weighted1 += f[W1, e] * middle
    return m, (total0, total1, weighted0, weighted1), (smallest, largest, lowest, highest)


@njit
def _extreme(m, f, side):
    """Return the breakpoint where every velocity is on the free side (the least motion)."""
    if side > 0:
        lowest = 0.0
        for e in range(m):
            lowest = min(lowest, f[LO, e])
        return -lowest + 0.0
    highest = 0.0
    for e in range(m):
        highest = max(highest, f[HI, e])
    return -highest + 0.0


# ----------------------------------------------------------------------------------------
# Where the root is
# ----------------------------------------------------------------------------------------


@njit
def _pivot(count, f, ix, low, high):
    """Return a breakpoint inside (low, high) of an active element: near their median."""
    if count < 32:
        e = ix[ACTIVE, count // 2]
        return -f[HI, e] if low < -f[HI, e] < high else -f[LO, e]
    picks = np.empty(9)
    for k in range(9):
        e = ix[ACTIVE, (2 * k + 1) * count // 18]
        value = -f[HI, e] if low < -f[HI, e] < high else -f[LO, e]
        q = k
        while q > 0 and picks[q - 1] > value:    # insertion sort of nine
            picks[q] = picks[q - 1]
            q -= 1
        picks[q] = value
    return picks[4]


@inline
def _locate(m, f, ix, s, mm, mp, mean):
    """
    Bracket the root of F(., s) and return its state (see `_bisect`).

    A few elements are walked piece by piece (`_walk`: full passes, no index lists);
    more are bisected. Both answer the same question to rounding; each is fuzzed
    against the stable `force_bounds` in the tests.
    """
    if m <= SMALL:
        state = _walk(m, f, s, mm, mp, mean)
        if state[2] == state[2]:
            return state
    return _bisect(m, f, ix, s, mm, mp)


@njit
def _bisect(m, f, ix, s, mm, mp):
    """
    Bracket the root of F(., s) by bisection on the breakpoints and return its state.

    Returns (stick, p, low, high, f): stick True: the root is the breakpoint p and f =
    (F0(p -), F1(p -), F0(p +), F1(p +)); else the root lies on the piece (low, high) and
    f = (a0, b0, c0, a1, b1, c1), F = (a0 + s a1) u^2 + (b0 + s b1) u + c0 + s c1 there.

    Each pivot p takes one pass over the active elements: those on the negative branch
    at p (both breakpoints above p) are set aside at the front of `aside`, those on the
    positive branch at the back, with their sums; the rest (at p or straddling it) stay
    in `active`. Once F(p -) and F(p +) say on which side of p the root is, the group on
    the other side joins its aggregate as a whole.
    """
    # at s = 0 (one balance) the sums weighted by the rates (W1) are never read
    timed = s != 0.0
    # aggregates per weight set: off the bracket on the negative branch (weight, c),
    # on the positive one, and straddling it throughout (a, b, c)
    nw0 = nc0 = pw0 = pc0 = sa0 = sb0 = sc0 = 0.0
    nw1 = nc1 = pw1 = pc1 = sa1 = sb1 = sc1 = 0.0
    low, high = -math.inf, math.inf
    count = m
    for j in range(m):
        ix[ACTIVE, j] = j
    rounds = 0
    while count > 0:
        rounds += 1
        if rounds > 2 * m + 2:    # only a NaN stops the bracket from shrinking
            nan = math.nan
            return False, nan, nan, nan, (nan, nan, nan, nan, nan, nan)
        p = _pivot(count, f, ix, low, high)
        # the groups' sums: weight and weighted c on each side, per weight set
        gnw0 = gnc0 = gnw1 = gnc1 = gpw0 = gpc0 = gpw1 = gpc1 = 0.0
        minus0 = plus0 = minus1 = plus1 = 0.0
        below = above = rest = 0
        for j in range(count):
            i = ix[ACTIVE, j]
            if p + f[HI, i] < 0.0:
                gnw0 += f[W0, i]
                gnc0 += f[W0, i] * f[NC, i]
                if timed:
                    gnw1 += f[W1, i]
                    gnc1 += f[W1, i] * f[NC, i]
                ix[ASIDE, below] = i
                below += 1
            elif p + f[LO, i] > 0.0:
                gpw0 += f[W0, i]
                gpc0 += f[W0, i] * f[PC, i]
                if timed:
                    gpw1 += f[W1, i]
                    gpc1 += f[W1, i] * f[PC, i]
                above += 1
                ix[ASIDE, m - above] = i
            else:
                if f[LO, i] == f[HI, i]:    # rigid, at rest at p: f jumps here
                    minus = f[NC, i] - mm * p
                    plus = f[PC, i] - mp * p
                else:
                    minus = plus = (f[MA, i] * p + f[MB, i]) * p + f[MC, i]
                minus0 += f[W0, i] * minus
                plus0 += f[W0, i] * plus
                if timed:
                    minus1 += f[W1, i] * minus
                    plus1 += f[W1, i] * plus
                ix[ACTIVE, rest] = i
                rest += 1
        pp = p * p
        base0 = (sa0 * pp + sb0 * p + sc0 + (nc0 + gnc0) - mm * (nw0 + gnw0) * p
                 + (pc0 + gpc0) - mp * (pw0 + gpw0) * p)
        base1 = (sa1 * pp + sb1 * p + sc1 + (nc1 + gnc1) - mm * (nw1 + gnw1) * p
                 + (pc1 + gpc1) - mp * (pw1 + gpw1) * p)
        minus0 += base0
        plus0 += base0
        minus1 += base1
        plus1 += base1
        f_minus = minus0 + s * minus1 if s != 0.0 else minus0
        f_plus = plus0 + s * plus1 if s != 0.0 else plus0
        if f_plus <= 0.0 and f_minus >= 0.0:
            return True, p, p, p, (minus0, minus1, plus0, plus1, 0.0, 0.0)
        if f_plus > 0.0:
            # the root is above p: the group below p is on the positive branch for good
            low = p
            pw0 += gpw0
            pc0 += gpc0
            pw1 += gpw1
            pc1 += gpc1
        else:
            high = p
            nw0 += gnw0
            nc0 += gnc0
            nw1 += gnw1
            nc1 += gnc1
        kept = 0
        for j in range(rest):    # the elements at p or straddling it
            i = ix[ACTIVE, j]
            if high <= -f[HI, i]:
                nw0 += f[W0, i]
                nc0 += f[W0, i] * f[NC, i]
                if timed:
                    nw1 += f[W1, i]
                    nc1 += f[W1, i] * f[NC, i]
            elif low >= -f[LO, i]:
                pw0 += f[W0, i]
                pc0 += f[W0, i] * f[PC, i]
                if timed:
                    pw1 += f[W1, i]
                    pc1 += f[W1, i] * f[PC, i]
            elif -f[HI, i] <= low and high <= -f[LO, i]:
                sa0 += f[W0, i] * f[MA, i]
                sb0 += f[W0, i] * f[MB, i]
                sc0 += f[W0, i] * f[MC, i]
                sa1 += f[W1, i] * f[MA, i]
                sb1 += f[W1, i] * f[MB, i]
                sc1 += f[W1, i] * f[MC, i]
            else:
                ix[ACTIVE, kept] = i
                kept += 1
        # the group on the root's side of p stays on the bracket
        if low == p:
            for j in range(below):
                ix[ACTIVE, kept] = ix[ASIDE, j]
                kept += 1
        else:
            for j in range(above):
                ix[ACTIVE, kept] = ix[ASIDE, m - 1 - j]
                kept += 1
        count = kept
    return False, 0.0, low, high, (sa0, sb0 - mm * nw0 - mp * pw0, sc0 + nc0 + pc0,
                                   sa1, sb1 - mm * nw1 - mp * pw1, sc1 + nc1 + pc1)


@inline
def _terms(f, e, negative, positive, counted, mm, mp):
    """
    Element e's terms of a piece (a0, b0, c0, a1, b1, c1); zeros unless counted.

    negative, positive: the element is on that branch; neither: it straddles. Every value
    is loaded and the branch selected, not jumped to, so that a pass vectorizes.
    """
    w0 = f[W0, e] if counted else 0.0
    w1 = f[W1, e] if counted else 0.0
    a, b, c, nc, pc = f[MA, e], f[MB, e], f[MC, e], f[NC, e], f[PC, e]
    a = 0.0 if negative | positive else a
    b = -mm if negative else -mp if positive else b
    c = nc if negative else pc if positive else c
    return w0 * a, w0 * b, w0 * c, w1 * a, w1 * b, w1 * c


@inline
def _add(x, y):
    return x[0] + y[0], x[1] + y[1], x[2] + y[2], x[3] + y[3], x[4] + y[4], x[5] + y[5]


@vectorized
def _sides(m, f, s, mm, mp, u):
    """
    One pass at u: the pieces of F(., s) just below and just above u, and u's neighbours.

    Returns (minus, plus, below, above, at_break): minus and plus are the piece on each
    side, (a0, b0, c0, a1, b1, c1) per weight set as `_locate` returns it; below, above:
    the nearest breakpoints strictly below and above u (-inf, inf if none); at_break: u
    is one. Compiled with its sums in any order: its loops run four elements at a time.
    """
    # the pieces on both sides are the same sums but for the elements with a breakpoint
    # at u: those go to the sums of one side each (rare, so in a loop of their own)
    both = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    breaks = 0.0
    for e in range(m):
        low, high = u + f[LO, e], u + f[HI, e]
        at = (low == 0.0) | (high == 0.0)
        breaks += 1.0 if at else 0.0
        both = _add(both, _terms(f, e, high < 0.0, low > 0.0, not at, mm, mp))
    minus = plus = both
    if breaks > 0.0:
        # below u the negative branch if u = -hi, above u the positive one if u = -lo,
        # else straddling
        for e in range(m):
            low, high = u + f[LO, e], u + f[HI, e]
            if low == 0.0 or high == 0.0:
                minus = _add(minus, _terms(f, e, high == 0.0, False, True, mm, mp))
                plus = _add(plus, _terms(f, e, False, low == 0.0, True, mm, mp))
    # u + x > 0 exactly when -x < u (a rounded sum keeps its sign); four reductions, as
    # the vectorizer takes them
    below_hi = below_lo = -math.inf
    above_hi = above_lo = math.inf
    for e in range(m):
        low, high = u + f[LO, e], u + f[HI, e]
        below_hi = fmax(below_hi, -f[HI, e] if high > 0.0 else -math.inf)
        below_lo = fmax(below_lo, -f[LO, e] if low > 0.0 else -math.inf)
        above_hi = fmin(above_hi, -f[HI, e] if high < 0.0 else math.inf)
        above_lo = fmin(above_lo, -f[LO, e] if low < 0.0 else math.inf)
    return (minus, plus, fmax(below_hi, below_lo), fmin(above_hi, above_lo), breaks > 0.0)


@inline
def _at(piece, s, u):
    """F(u, s) on a piece (a0, b0, c0, a1, b1, c1)."""
    return (((piece[0] + s * piece[3]) * u + piece[1] + s * piece[4]) * u
            + piece[2] + s * piece[5])


@inline
def _step(piece, s, low, high):
    """Return the root of a piece's quadratic continued over [low, high]: the next point."""
    a = piece[0] + s * piece[3]
    b = piece[1] + s * piece[4]
    c = piece[2] + s * piece[5]
    return root(a, b, c, b * b - 4.0 * a * c, low, high, False, True)


@inline
def _walk(m, f, s, mm, mp, mean):
    """
    `_bisect`'s answer by Newton steps over the pieces, each a full pass over the body.

    From where the mean velocity is 0, each step goes to the root of the current piece's
    quadratic continued beyond it (or to its next breakpoint), passing at least one
    breakpoint and never leaving the bracket of the signs seen; it ends when the root lies
    on the piece at hand, in two or three passes on a body of ten. Returns NaN in place
    of low if it has not ended after a step per breakpoint (the caller bisects then).
    """
    total = mean[0] + s * mean[1]
    u = -(mean[2] + s * mean[3]) / total if total > 0.0 else 0.0
    left, right = -math.inf, math.inf    # the root is in [left, right]
    for _ in range(2 * m + 2):
        minus, plus, below, above, at_break = _sides(m, f, s, mm, mp, u)
        if _at(minus, s, u) >= 0.0 and _at(plus, s, u) <= 0.0:
            if at_break:
                return True, u, u, u, ((minus[0] * u + minus[1]) * u + minus[2],
                                       (minus[3] * u + minus[4]) * u + minus[5],
                                       (plus[0] * u + plus[1]) * u + plus[2],
                                       (plus[3] * u + plus[4]) * u + plus[5], 0.0, 0.0)
            return False, 0.0, below, above, plus
        if _at(plus, s, u) > 0.0:
            if above == math.inf or _at(plus, s, above) <= 0.0:
                return False, 0.0, u if at_break else below, above, plus
            left = above    # F > 0 on (u, above)
            r = _step(plus, s, above, right)
            u = r if above < r < right else above
        else:
            if below == -math.inf or _at(minus, s, below) >= 0.0:
                return False, 0.0, below, u if at_break else above, minus
            right = below
            r = _step(minus, s, left, below)
            u = r if left < r < below else below
    nan = math.nan
    return False, nan, nan, nan, (nan, nan, nan, nan, nan, nan)


@inline
def _piece_root(f, s, low, high):
    a = f[0] + s * f[3]
    b = f[1] + s * f[4]
    c = f[2] + s * f[5]
    return root(a, b, c, b * b - 4.0 * a * c, low, high,
                low == -math.inf or high == math.inf, True)


# ----------------------------------------------------------------------------------------
# One balance
# ----------------------------------------------------------------------------------------


@njit
def _bounds(lengths, rates, tm, tp, mm, mp, u):
    """(F(u+), F(u-)) summed segment by segment in the stable form (velocities v = u + V)."""
    lower = upper = 0.0
    v = 0.0
    for i in range(len(rates)):
        after = v + rates[i]
        v_low = u + min(v, after)
        v_high = u + max(v, after)
        v = after
        width = v_high - v_low
        mean_neg = tm - mm * 0.5 * (min(v_low, 0.0) + min(v_high, 0.0))
        mean_pos = -tp - mp * 0.5 * (max(v_low, 0.0) + max(v_high, 0.0))
        if width > 0.0:
            negative = min(max(-v_low / width, 0.0), 1.0)
            phi = negative * mean_neg + (1.0 - negative) * mean_pos
            lower += lengths[i] * phi
            upper += lengths[i] * phi
        elif v_low < 0.0:
            lower += lengths[i] * mean_neg
            upper += lengths[i] * mean_neg
        elif v_low > 0.0:
            lower += lengths[i] * mean_pos
            upper += lengths[i] * mean_pos
        else:
            lower -= lengths[i] * tp
            upper += lengths[i] * tm
    return lower, upper


@njit
def _verified(lengths, rates, tm, tp, mm, mp, u):
    """Return u if 0 is in F(u) by `_bounds`, else the root found by bisection on it."""
    drag = mm + mp
    fixed = moving = 0.0
    v = 0.0
    low = high = 0.0
    for i in range(len(rates)):
        after = v + rates[i]
        # rounding tolerance: 1e-12 of the friction's size near v per length, summed
        fixed += lengths[i] * (tm + tp + drag * (abs(v) + abs(after)))
        moving += drag * lengths[i]
        v = after
        low = min(low, -v)
        high = max(high, -v)
    for _ in range(201):
        lower, upper = _bounds(lengths, rates, tm, tp, mm, mp, u)
        tolerance = 1e-12 * (fixed + moving * abs(u))
        if upper < -tolerance:
            high = u
        elif lower > tolerance:
            low = u
        else:
            return u
        middle = 0.5 * (low + high)
        if middle == low or middle == high:
            break
        u = middle
    return 0.5 * (low + high)


@njit
def _ill_conditioned(m, spread):
    """Tell whether a moving rate is tiny against the largest velocity offset."""
    smallest, largest, lowest, highest = spread
    if smallest == math.inf:
        return False
    scale = max(highest, -lowest)
    if m <= SMALL:
        return smallest < ILL_CONDITIONED * max(scale, largest)
    return smallest < ILL_CONDITIONED_LARGE * scale


@njit
def solve(lengths: FloatArray, rates: FloatArray, tm: float, tp: float, mm: float, mp: float,
          floats: FloatArray, ints: IndexArray) -> float:
    """
    Return the left-end velocity u [m/s] with 0 in F(u) (2.6).

    lengths, rates: (N,) [m], [m/s]; tm, tp, mm, mp: the law; floats (9, >= N) and
    ints (2, >= N): scratch (its rows become the `workspace`). Where a side of the law is
    frictionless the zero set of F is a half-line; the velocity then is its finite end
    (the least motion that balances).
    """
    # the arrays are the caller's, alive through this call (see _integrate_rows)
    return _solve(unowned(lengths), unowned(rates), tm, tp, mm, mp, unowned(floats),
                  unowned(ints))


@njit
def _solve(lengths, rates, tm, tp, mm, mp, f, ix):
    if len(rates) == 1:
        return single_velocity(rates[0], tm, tp, mm, mp)
    m, mean, spread = elements(lengths, rates, tm, tp, mm, mp, f)
    side = free_side(tm, tp, mm, mp)
    if side != 0:
        return _extreme(m, f, side)
    stick, p, low, high, piece = _locate(m, f, ix, 0.0, mm, mp, mean)
    u = p if stick else _piece_root(piece, 0.0, low, high)
    if _ill_conditioned(m, spread):
        return _verified(lengths, rates, tm, tp, mm, mp, u)
    return u


# ----------------------------------------------------------------------------------------
# One interval
# ----------------------------------------------------------------------------------------


@inline
def _gauss(f, low, high, start, stop, nodes, weights):
    half = 0.5 * (stop - start)
    total = 0.0
    for q in range(len(nodes)):
        total += weights[q] * _piece_root(f, start + half * (nodes[q] + 1.0), low, high)
    return half * total


@njit
def _smooth(f, low, high, start, stop, scale):
    """
    Integral of the piece's root over [start, stop]: Gauss 4 against 2, then 8 against 4.

    Over a 5 ms setpoint interval u(s) is nearly linear and the 4-node rule is already
    exact to rounding. Where it is not, the adaptive rule (16 against 8 nodes) refines
    the worst part first; u(s) is analytic on a piece, so a few subdivisions reach
    RELATIVE, and the budget only guards against a pathological piece (then the best
    estimate is returned).
    """
    g4 = _gauss(f, low, high, start, stop, _X4, _W4)
    g2 = _gauss(f, low, high, start, stop, _X2, _W2)
    if abs(g4 - g2) <= RELATIVE * max(abs(g4), scale * (stop - start)):
        return g4
    g8 = _gauss(f, low, high, start, stop, _X8, _W8)
    if abs(g8 - g4) <= RELATIVE * max(abs(g8), scale * (stop - start)):
        return g8
    size = 2 * MAX_PARTS + 2
    a = np.empty(size)
    b = np.empty(size)
    fine = np.empty(size)
    error = np.empty(size)
    a[0], b[0] = start, stop
    fine[0] = _gauss(f, low, high, start, stop, _X16, _W16)
    error[0] = abs(fine[0] - g8)
    parts = 1
    for _ in range(MAX_PARTS):
        total = errors = 0.0
        worst = 0
        for k in range(parts):
            total += fine[k]
            errors += error[k]
            if error[k] > error[worst]:
                worst = k
        if errors <= RELATIVE * max(abs(total), scale * (stop - start)):
            return total
        left, right = a[worst], b[worst]
        middle = 0.5 * (left + right)
        for k, (x, y) in enumerate(((left, middle), (middle, right))):
            slot = worst if k == 0 else parts
            a[slot], b[slot] = x, y
            fine[slot] = _gauss(f, low, high, x, y, _X16, _W16)
            error[slot] = abs(fine[slot] - _gauss(f, low, high, x, y, _X8, _W8))
        parts += 1
    total = 0.0
    for k in range(parts):
        total += fine[k]
    return total


@inline
def _split(m, mean, f, ix, duration, scale, mm, mp, stack):
    """Integral of u over [0, duration], split where the state changes."""
    stack[0, 0], stack[0, 1] = 0.0, duration
    depth = 1
    total = 0.0
    while depth > 0:
        depth -= 1
        start, stop = stack[depth, 0], stack[depth, 1]
        if not stop > start:
            continue
        mid = 0.5 * (start + stop)
        stick, p, low, high, piece = _locate(m, f, ix, mid, mm, mp, mean)
        # F at the stick's two sides, or at the piece's ends: linear in s
        if stick:
            checks = ((piece[0], piece[1]), (piece[2], piece[3]))
        else:
            lo_end = low if low != -math.inf else 0.0
            hi_end = high if high != math.inf else 0.0
            a0, b0, c0, a1, b1, c1 = piece
            checks = (((a0 * lo_end + b0) * lo_end + c0,
                       ((a1 * lo_end + b1) * lo_end + c1) if low != -math.inf else 0.0),
                      ((a0 * hi_end + b0) * hi_end + c0,
                       ((a1 * hi_end + b1) * hi_end + c1) if high != math.inf else 0.0))
        before, after = start, stop
        for f0, f1 in checks:
            if f1 != 0.0:
                t = -f0 / f1
                if start < t < stop:
                    if t <= mid:
                        before = max(before, t)
                    else:
                        after = min(after, t)
        if stick:
            total += p * (after - before)
        elif piece[3] == 0.0 and piece[4] == 0.0 and piece[5] == 0.0:
            total += _piece_root(piece, mid, low, high) * (after - before)   # F does not move
        else:
            total += _smooth(piece, low, high, before, after, scale)
        if depth + 2 > len(stack):
            bigger = np.empty((2 * len(stack), 2))
            bigger[:depth] = stack[:depth]
            stack = bigger
        stack[depth, 0], stack[depth, 1] = start, before
        stack[depth + 1, 0], stack[depth + 1, 1] = after, stop
        depth += 2
    return total


@inline
def _interval(lengths, final, duration, tm, tp, mm, mp, rates, f, ix, stack):
    """
    Displacement [m] of x1 while the lengths move linearly from lengths to final.

    lengths, final: (N,) [m] at the interval's start and end; duration [s]; rates: (N,)
    scratch; f, ix, stack: the workspace.
    """
    count = len(lengths)
    body = 0.0
    for i in range(count):
        body += lengths[i]
    # a length change within rounding of the arc-length (a rigid segment's lengths
    # evaluated at two times) is no rate: such 1e-14 rates made the event split miss
    # a cut (docs/paper-notes.md, "Rounding noise in rigid segments")
    noise = NOISE * body
    ratio = final[0] / lengths[0]
    breather = True
    total = scale = 0.0
    for i in range(count):
        change = final[i] - lengths[i]
        rate = change / duration if abs(change) > noise else 0.0
        rates[i] = rate
        total += rate
        scale += abs(rate)
        breather = breather and final[i] / lengths[i] == ratio
    if count == 1:
        # one segment: F(u, s) = l(s) phi(u), u constant (3.2)
        return single_velocity(rates[0], tm, tp, mm, mp) * duration
    side = free_side(tm, tp, mm, mp)
    if side != 0:
        # u is the extreme breakpoint, fixed while the rates are
        m, _, _ = elements(lengths, rates, tm, tp, mm, mp, f)
        return _extreme(m, f, side) * duration
    if breather:
        # one scale factor: the velocity is linear along the whole body, which balances
        # as one segment of the total length and rate
        return single_velocity(total, tm, tp, mm, mp) * duration
    m, mean, _ = elements(lengths, rates, tm, tp, mm, mp, f)
    return _split(m, mean, f, ix, duration, scale + 1e-300, mm, mp, stack)


@njit
def split(lengths: FloatArray, rates: FloatArray, duration: float, law: FloatArray) -> float:
    """Return the event-split integral [m] alone, without the constant-velocity shortcuts."""
    tm, tp, mm, mp = law[0], law[1], law[2], law[3]
    floats, ints = workspace(len(rates))
    m, mean, _ = elements(lengths, rates, tm, tp, mm, mp, floats)
    scale = 0.0
    for i in range(len(rates)):
        scale += abs(rates[i])
    return _split(m, mean, floats, ints, duration, scale + 1e-300, mm, mp, np.empty((64, 2)))


@njit
def integrate_rows(start: FloatArray, end: FloatArray, durations: FloatArray, laws: FloatArray,
                   out: FloatArray) -> None:
    """
    Fill out (B,) with the displacement [m] of x1 of each row over its interval.

    start, end: (B, N) lengths [m]; durations: (B,) [s] > 0; laws: (B, 4), or (1, 4)
    for one law on every row.
    """
    count = start.shape[1]
    floats, ints = workspace(count)
    _integrate_rows(start, end, durations, laws, out, floats, ints, np.empty((3, count)),
                    np.empty((64, 2)))


@njit
def _integrate_rows(start, end, durations, laws, out, floats, ints, rows, stack):
    # the scratch is the caller's, alive through this call, and seen here through views
    # that own nothing (jit.unowned); each row is copied in, not sliced: no reference is
    # counted per row
    f, ix, scratch, stack = unowned(floats), unowned(ints), unowned(rows), unowned(stack)
    lengths, final, rates = scratch[0], scratch[1], scratch[2]
    shared = laws.shape[0] == 1
    for r in range(start.shape[0]):
        for i in range(start.shape[1]):
            lengths[i] = start[r, i]
            final[i] = end[r, i]
        k = 0 if shared else r
        out[r] = _interval(lengths, final, durations[r], laws[k, 0], laws[k, 1], laws[k, 2],
                           laws[k, 3], rates, f, ix, stack)


@njit
def solve_rows(lengths: FloatArray, rates: FloatArray, laws: FloatArray,
               out: FloatArray) -> None:
    """Fill out (B,) with the balanced velocity [m/s] of each row (B, N) on its law (B, 4)."""
    count = lengths.shape[1]
    floats, ints = workspace(count)
    _solve_rows(lengths, rates, laws, out, floats, ints, np.empty((2, count)))


@njit
def _solve_rows(lengths, rates, laws, out, floats, ints, rows):
    # as _integrate_rows: views that own nothing, rows copied in
    f, ix, scratch = unowned(floats), unowned(ints), unowned(rows)
    body, moving = scratch[0], scratch[1]
    for r in range(lengths.shape[0]):
        for i in range(lengths.shape[1]):
            body[i] = lengths[r, i]
            moving[i] = rates[r, i]
        out[r] = _solve(body, moving, laws[r, 0], laws[r, 1], laws[r, 2], laws[r, 3], f, ix)


def array(values: npt.ArrayLike) -> FloatArray:
    """
    Return values as float64, C-contiguous and writable: the types the cache holds.

    numba types a read-only array (a broadcast view, np.frombuffer over a bag's bytes)
    apart from a writable one, and would compile the whole kernel again for it.
    """
    out = np.ascontiguousarray(values, dtype=float)
    return out if out.flags.writeable else out.copy()


# warm()'s parts, compiled apart: the one-body entries (solve, split) and the row-wise ones
# (solve_rows, integrate_rows)
WARM_PARTS = ('single', 'rows')


def warm(parts: Sequence[str] = WARM_PARTS) -> None:
    """
    Compile (or load from the cache) the entries of `parts` on the types the wrappers pass.

    numba compiles in one thread, so `make setup` compiles the two parts in two processes
    at once, then warms all of them in one (from the cache; it fills any entry a race left
    out of an index).
    """
    law = np.array([1.0, 0.5, 2.0, 0.7])
    lengths = np.array([0.5, 0.3, 0.2])
    if 'single' in parts:
        solve(lengths, np.array([0.1, 0.0, -0.2]), 1.0, 0.5, 2.0, 0.7, np.empty((9, 3)),
              np.empty((2, 3), dtype=np.intp))
        split(lengths, np.array([0.1, 0.0, -0.2]), 0.01, law)
    if 'rows' in parts:
        solve_rows(np.array([lengths]), np.array([[0.1, 0.0, -0.2]]), np.array([law]),
                   np.empty(1))
        integrate_rows(np.array([[0.5, 0.3, 0.2], [0.5, 0.3, 0.2]]),
                       np.array([[0.6, 0.3, 0.1], [0.5, 0.4, 0.2]]), np.array([0.01, 0.02]),
                       np.array([law, law]), np.empty(2))


if __name__ == '__main__':
    unknown = set(sys.argv[1:]) - set(WARM_PARTS)
    if unknown:
        raise SystemExit(f'kernel: unknown part(s) {sorted(unknown)}; the parts: {WARM_PARTS}')
    warm(sys.argv[1:] or WARM_PARTS)
