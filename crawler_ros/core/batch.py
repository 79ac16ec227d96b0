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
Many crawlers, or many intervals, integrated in one vectorised call.

step() is integrate_interval over B rows at once: row b moves its N lengths linearly from
lengths_start[b] to lengths_end[b] over durations[b] on its own friction law, and the
displacement of its left end is returned. The algorithm is that of integrate.py, vectorised
over the rows (no Python loop over rows; the loops over the N segments are each one array
operation over all rows): the breakpoints -V_k are ranked per row (ties in index order, as
balance.PiecewiseForce sorts them), F(b -) and F(b +) tabulated at the interval's midpoint,
the root located there, its piece summed directly. A row whose state cannot change inside
the interval (F monotone in u and linear in s: the signs at the piece's ends, or at the
stick, decide) is one part, integrated by Gauss-Legendre with 8 nodes checked against 4
(to 1e-14 relative, else the adaptive 16-against-8 rule); the other rows are cut at their
events as integrate.py cuts them. Sticks and constant-velocity rows (one segment, one scale
factor, a free side) are exact. Results equal integrate_interval to rounding (1e-12
relative is tested in test/test_batch.py).

batch_cycle_displacements() runs whole strokes: each is sampled by schedule.Schedule (the
setpoints the nodes send, to the nanosecond), all intervals of all strokes go through one
step() call, and each stroke's intervals are summed in order as schedule.run_cycles does.
"""

import numpy as np

from .balance import SMALL
from .friction import Friction
from .integrate import general_interval
from .schedule import NS, Schedule

_X16, _W16 = np.polynomial.legendre.leggauss(16)
_X8, _W8 = np.polynomial.legendre.leggauss(8)
_NODES = np.concatenate([_X16, _X8])
_RELATIVE = 1e-14
_MAX_LEVELS = 40
# rows per block: bounds the temporaries (about 30 arrays of N + 1 by CHUNK)
CHUNK = 8192
# this many rows with a state change or fewer go through the scalar integrator
_FEW = 16
# bodies of more breakpoints than this go row by row (ranks by counting are O(N^2))
_NARROW = 24


def law_array(frictions, rows: int) -> np.ndarray:
    """
    Return the laws as a (rows, 4) array: tau_minus, tau_plus, mu_minus, mu_plus.

    `frictions` is one Friction for every row, a sequence of Friction, or an array (4,)
    or (rows, 4); every row is checked as Friction checks one law.
    """
    if isinstance(frictions, Friction):
        frictions = [frictions]
    if len(frictions) and isinstance(frictions[0], Friction):
        laws = np.array([[f.tau_minus, f.tau_plus, f.mu_minus, f.mu_plus] for f in frictions])
    else:
        laws = np.array(frictions, dtype=float)
    laws = np.broadcast_to(laws, (rows, 4)).astype(float)
    if not np.all(np.isfinite(laws)) or np.any(laws < 0.0):
        raise ValueError('friction: every tau and mu must be finite and >= 0')
    if np.any(~laws.any(axis=1)):
        raise ValueError('friction: tau_minus, tau_plus, mu_minus, mu_plus are all zero '
                         '(no interaction with the substrate, footnote 1)')
    return laws


def step(lengths_start, lengths_end, durations, frictions) -> np.ndarray:
    """
    Return the displacement of x1 of each row over its interval, shape (B,).

    lengths_start, lengths_end: (B, N) lengths [m] at the ends of the interval; durations:
    (B,) [s], > 0; frictions: see law_array. Equal to integrate_interval row by row.
    """
    start = np.atleast_2d(np.asarray(lengths_start, dtype=float))
    end = np.atleast_2d(np.asarray(lengths_end, dtype=float))
    rows, count = start.shape
    if end.shape != start.shape:
        raise ValueError(f'lengths_end has shape {end.shape}, lengths_start {start.shape}')
    duration = np.broadcast_to(np.asarray(durations, dtype=float), (rows,))
    laws = law_array(frictions, rows)
    rates = (end - start) / duration[:, None]
    out = np.empty(rows)
    tm, tp, mm, mp = laws.T
    side = np.where((tp == 0.0) & (mp == 0.0), 1, np.where((tm == 0.0) & (mm == 0.0), -1, 0))
    if count == 1:
        constant = np.ones(rows, dtype=bool)
    else:
        ratio = end / start
        constant = (side != 0) | np.all(ratio == ratio[:, :1], axis=1)
    if constant.any():
        rows_c = np.flatnonzero(constant)
        velocity = _constant_velocity(rates[rows_c], laws[rows_c], side[rows_c])
        out[rows_c] = velocity * duration[rows_c]
    general = np.flatnonzero(~constant)
    for offset in range(0, len(general), CHUNK):
        block = general[offset:offset + CHUNK]
        out[block] = _general(start[block], rates[block], duration[block], laws[block])
    return out


def _constant_velocity(rates, laws, side):
    """Return u where F(u, s) only scales: the extreme breakpoint, or one segment (3.2)."""
    offsets = np.cumsum(rates, axis=1)
    lowest = np.minimum(offsets.min(axis=1), 0.0)
    highest = np.maximum(offsets.max(axis=1), 0.0)
    # a breather balances as one segment of the total length and rate
    total = np.sum(rates, axis=1)
    lo, hi = np.minimum(total, 0.0), np.maximum(total, 0.0)
    tm, tp, mm, mp = laws.T
    width = hi - lo
    moving = width > 0.0
    inv = 1.0 / np.where(moving, width, 1.0)
    root = _roots(0.5 * (mm - mp) * inv, (-tp - tm - mp * hi + mm * lo) * inv,
                  (-tp * hi - tm * lo - 0.5 * mp * hi * hi + 0.5 * mm * lo * lo) * inv,
                  -hi, -lo, np.zeros(len(total), dtype=bool))
    u = np.where(moving, root, 0.0)
    u = np.where(side > 0, -lowest, np.where(side < 0, -highest, u))
    return u + 0.0   # no -0.0


def _roots(a, b, c, low, high, outer):
    """Return the decreasing root of a u^2 + b u + c on [low, high] (small_root)."""
    with np.errstate(divide='ignore', invalid='ignore', over='ignore'):
        disc = np.sqrt(np.maximum(b * b - 4.0 * a * c, 0.0))
        inner = np.where(b <= 0.0, 2.0 * c / (disc - b), (-b - disc) / (2.0 * a))
        linear = np.where(b < 0.0, -c / np.where(b < 0.0, b, 1.0),
                          np.where(np.isinf(high), low, high))
        u = np.where(outer, linear, inner)
        finite_high = np.isfinite(high)
        h = np.where(finite_high, high, 0.0)
        u = np.where(finite_high & ((a * h + b) * h + c >= 0.0), high, u)
        finite_low = np.isfinite(low)
        g = np.where(finite_low, low, 0.0)
        u = np.where(finite_low & ((a * g + b) * g + c <= 0.0), low, u)
        u = np.where(np.isnan(u), low, u)
    return np.minimum(np.maximum(u, low), high)


def _general(start, rates, duration, laws):
    """
    Rows without a state change inside the interval in one pass; the others by part.

    Layout: segments along axis 0, rows along axis 1, so that every step over segments
    is one vectorised operation over all rows. A row's root stays on one piece (or one
    stick) over the whole interval when none of F(b -, s), F(b +, s), linear in s,
    changes sign between s = 0 and s = duration: then one part, located at its midpoint.
    """
    rows, count = start.shape
    if count + 1 > _NARROW:
        # long bodies: few moving segments reduce to a few elements in the scalar path
        few = 2 * np.count_nonzero(rates, axis=1) + 1 <= SMALL
        out = np.empty(rows)
        many = np.flatnonzero(~few)
        if len(many):
            out[many] = _general_rows(start[many], rates[many], duration[many], laws[many])
        for row in np.flatnonzero(few) if count >= 200 else ():
            out[row] = general_interval(start[row], rates[row], float(duration[row]),
                                        Friction(*laws[row].tolist()))
        if count < 200 and few.any():
            rest = np.flatnonzero(few)
            out[rest] = _general_rows(start[rest], rates[rest], duration[rest], laws[rest])
        return out
    w0 = np.ascontiguousarray(start.T)
    w1 = np.ascontiguousarray(rates.T)
    tm, tp, mm, mp = (np.ascontiguousarray(column) for column in laws.T)
    offsets = np.empty((count + 1, rows))
    offsets[0] = 0.0
    for i in range(count):    # sequential, as np.cumsum: the same V as integrate_interval
        np.add(offsets[i], w1[i], out=offsets[i + 1])
    lo = np.minimum(offsets[:-1], offsets[1:])
    hi = np.maximum(offsets[:-1], offsets[1:])
    middle = 0.5 * (lo + hi)
    width = hi - lo
    rigid = (width == 0.0).astype(float)
    inv = (1.0 - rigid) / (width + rigid)
    nc = tm - mm * middle
    pc = -tp - mp * middle
    ma = (0.5 * (mm - mp)) * inv
    mb = (-tp - tm - mp * hi + mm * lo) * inv
    mc = (0.5 * (mm * lo * lo - mp * hi * hi) - tp * hi - tm * lo) * inv
    # ranks of the breakpoints -V_k, ascending, ties in index order (a stable sort)
    rank = np.zeros((count + 1, rows), dtype=np.intp)
    for j in range(count + 1):
        for k in range(j + 1, count + 1):
            before = offsets[j] >= offsets[k]          # -V_j <= -V_k
            rank[k] += before
            rank[j] += ~before
    columns = np.arange(rows)
    gather = np.empty((count + 1) * rows, dtype=np.intp)
    gather[(rank * rows + columns).ravel()] = (np.arange(count + 1)[:, None] * rows
                                               + columns).ravel()
    gather = gather.reshape(count + 1, rows)
    points = -np.take(offsets, gather)
    first = np.minimum(rank[:-1], rank[1:])
    last = np.maximum(rank[:-1], rank[1:])
    left_first = (rank[:-1] < rank[1:]).astype(float)
    # F(b -, s) and F(b +, s) at the midpoint s = duration / 2, from the table of F's
    # coefficients on the pieces: a segment's steps (mid - neg at its first breakpoint,
    # pos - mid at its last) are put on its left (k = i) or right (k = i + 1) breakpoint
    mid = 0.5 * duration
    w = w0 + mid * w1
    total = w.sum(axis=0)
    base = (np.zeros(rows), -mm * total, np.einsum('ij,ij->j', w, nc))
    outer_piece = (np.zeros(rows), -mp * total, np.einsum('ij,ij->j', w, pc))
    table = np.empty((3, count + 2, rows))
    # (buffers reused across the three columns: fresh arrays this size fault in pages)
    e, x = np.empty((count, rows)), np.empty((count, rows))
    steps, ranked = np.empty((count + 1, rows)), np.empty((count + 1, rows))
    for c, (enter, leave) in enumerate(zip((ma, mb + mm, mc - nc),
                                           (-ma, -mp - mb, pc - mc))):
        np.multiply(w, enter, out=e)
        np.multiply(w, leave, out=x)
        on_left = steps[:-1]
        np.subtract(e, x, out=on_left)
        on_left *= left_first
        on_left += x
        steps[-1] = 0.0
        e += x
        e -= on_left
        steps[1:] += e
        np.take(steps, gather, out=ranked)
        column = table[c]
        column[0] = base[c]
        for q in range(count):
            np.add(column[q], ranked[q], out=column[q + 1])
        column[count + 1] = outer_piece[c]   # the outer piece exactly, as PiecewiseForce
    a, b, c = table
    left = (a[:-1] * points + b[:-1]) * points + c[:-1]
    right = (a[1:] * points + b[1:]) * points + c[1:]
    # locate every row at its midpoint: the first breakpoint with F(b +) <= 0
    below = right <= 0.0
    j = np.argmax(below, axis=0)
    at_j = j * rows + columns
    found = np.take(below, at_j)
    stick_left, stick_right = np.take(left, at_j), np.take(right, at_j)
    stick = found & (stick_left >= 0.0)
    k = np.where(found, j, count + 1)
    # F is monotone in u, so the state changes inside the interval only if F at the
    # stick, or at an end of the piece, changes sign (it is linear in s). At a stick,
    # |dF/ds| = |sum_i ldot_i phi_i| <= sum |ldot| max |f| bounds it
    span = offsets.max(axis=0) - offsets.min(axis=0)
    slope = np.abs(w1).sum(axis=0) * (tm + tp + (mm + mp) * span)
    nearest = np.minimum(np.abs(stick_left), np.abs(stick_right))
    changes = stick & ~(nearest > mid * slope * (1.0 + 1e-9) + 1e-300)
    # the piece's coefficients, summed segment by segment (not from the table: its
    # running sums carry the large steps of slow segments and cancel)
    negative = k <= first
    positive = k > last
    straddle = 1.0 - negative - positive
    chosen = (straddle * ma,
              negative * -mm + positive * -mp + straddle * mb,
              negative * nc + positive * pc + straddle * mc)
    coefficients = [np.einsum('ij,ij->j', w, c) for w in (w0, w1) for c in chosen]
    low = np.take(points, np.maximum(k - 1, 0) * rows + columns)
    low[k == 0] = -np.inf
    high = np.take(points, np.minimum(k, count) * rows + columns)
    high[k == count + 1] = np.inf
    outer = (k == 0) | (k == count + 1)
    a0, b0, c0, a1, b1, c1 = coefficients
    for end in (low, high):
        finite = np.isfinite(end)
        e = np.where(finite, end, 0.0)
        f0 = (a0 * e + b0) * e + c0
        f1 = (a1 * e + b1) * e + c1
        changes |= ~stick & finite & (f0 * (f0 + duration * f1) < 0.0)
    scale = np.abs(w1).sum(axis=0) + 1e-300
    skip = stick | changes
    out = _one_part(duration, coefficients, low, high, outer, scale, skip)
    out[stick] = (np.take(points, at_j) * duration)[stick]
    hard = np.flatnonzero(changes)
    if len(hard) > _FEW:
        out[hard] = _general_rows(start[hard], rates[hard], duration[hard], laws[hard])
    for row in hard if len(hard) <= _FEW else ():
        # a few rows: the scalar integrator costs less than the vectorised set-up
        out[row] = general_interval(start[row], rates[row], float(duration[row]),
                                    Friction(*laws[row].tolist()))
    return out


_X4, _W4 = np.polynomial.legendre.leggauss(4)
_X12 = np.concatenate([_X8, _X4])[:, None]


def _one_part(duration, coefficients, low, high, outer, scale, skip):
    """
    Integral of the root over [0, duration] per row: Gauss 8 checked against Gauss 4.

    The error of 4 nodes bounds that of 8 many times over; a row that misses 1e-14 goes
    to the adaptive 16-against-8 rule of integrate.py instead.
    """
    a0, b0, c0, a1, b1, c1 = coefficients
    half = 0.5 * duration
    s = half * (_X12 + 1.0)
    a = a0 + s * a1
    b = b0 + s * b1
    c = c0 + s * c1
    disc = b * b
    disc -= 4.0 * a * c
    np.maximum(disc, 0.0, out=disc)
    np.sqrt(disc, out=disc)
    # the decreasing root (-b - disc) / 2a = 2c / (disc - b), each form where it is stable;
    # b is linear in s, so b <= 0 at both ends holds on the whole part (the usual case)
    other = np.flatnonzero((b0 > 0.0) | (b0 + duration * b1 > 0.0))
    with np.errstate(divide='ignore', invalid='ignore', over='ignore'):
        if len(other):
            ao, bo, do = a[:, other], b[:, other], disc[:, other]
            co = c[:, other]
            positive = (bo > 0.0).astype(float)
            q = 0.5 * (do * (1.0 - 2.0 * positive) - bo)
            general = (co + positive * (q - co)) / (q + positive * (ao - q))
        disc -= b
        u = np.divide(2.0 * c, disc, out=disc)
        if len(other):
            u[:, other] = general
    u = np.fmin(np.fmax(u, low), high, out=u)
    g8 = half * (_W8 @ u[:8])
    g4 = half * (_W4 @ u[8:])
    good = np.abs(g8 - g4) <= _RELATIVE * np.maximum(np.abs(g8), scale * duration)
    good &= np.isfinite(g8)
    bad = np.flatnonzero(~(good | skip))
    if len(bad):
        g8[bad] = _adaptive(np.zeros(len(bad)), duration[bad],
                            tuple(x[bad] for x in coefficients), low[bad], high[bad],
                            outer[bad], scale[bad])
    return g8


def _general_rows(start, rates, duration, laws):
    """Integrate every row split at its events (integrate.general_interval, vectorised)."""
    rows, count = start.shape
    tm, tp, mm, mp = (column[:, None] for column in laws.T)
    offsets = np.zeros((rows, count + 1))
    np.cumsum(rates, axis=1, out=offsets[:, 1:])
    order = np.argsort(-offsets, axis=1, kind='stable')
    points = -np.take_along_axis(offsets, order, axis=1)          # sorted breakpoints
    rank = np.empty_like(order)
    np.put_along_axis(rank, order, np.arange(count + 1)[None, :], axis=1)
    first = np.minimum(rank[:, :-1], rank[:, 1:])
    last = np.maximum(rank[:, :-1], rank[:, 1:])
    lo = np.minimum(offsets[:, :-1], offsets[:, 1:])
    hi = np.maximum(offsets[:, :-1], offsets[:, 1:])
    middle = 0.5 * (lo + hi)
    width = hi - lo
    rigid = width == 0.0
    inv = np.where(rigid, 0.0, 1.0 / np.where(rigid, 1.0, width))
    # branch coefficients of phi_i (balance._branch_coefficients): (0, -mm, nc), (0, -mp, pc)
    nc = tm - mm * middle
    pc = -tp - mp * middle
    ma = 0.5 * (mm - mp) * inv
    mb = (-tp - tm - mp * hi + mm * lo) * inv
    mc = (-tp * hi - tm * lo - 0.5 * mp * hi * hi + 0.5 * mm * lo * lo) * inv
    enter = (ma, mb + mm, mc - nc)           # mid - neg, at rank first
    leave = (-ma, -mp - mb, pc - mc)          # pos - mid, at rank last
    first_is_left = rank[:, :-1] < rank[:, 1:]
    weights = (start, rates)
    left, right = [], []
    for w in weights:
        base = (np.zeros(rows), -mm[:, 0] * w.sum(axis=1), np.einsum('ij,ij->i', w, nc))
        outer = (np.zeros(rows), -mp[:, 0] * w.sum(axis=1), np.einsum('ij,ij->i', w, pc))
        table = []
        for c in range(3):
            e, x = w * enter[c], w * leave[c]
            at_left = np.where(first_is_left, e, x)     # segment i's step at breakpoint i
            at_right = np.where(first_is_left, x, e)    # and at breakpoint i + 1
            steps = np.zeros((rows, count + 1))
            steps[:, :-1] += at_left
            steps[:, 1:] += at_right
            sorted_steps = np.take_along_axis(steps, order, axis=1)
            column = np.empty((rows, count + 2))
            column[:, 0] = 0.0
            np.cumsum(sorted_steps, axis=1, out=column[:, 1:])
            column += base[c][:, None]
            column[:, -1] = outer[c]   # the outer piece exactly, as PiecewiseForce
            table.append(column)
        left.append((table[0][:, :-1] * points + table[1][:, :-1]) * points + table[2][:, :-1])
        right.append((table[0][:, 1:] * points + table[1][:, 1:]) * points + table[2][:, 1:])
    # cuts: where F(b -, s) or F(b +, s) crosses zero inside the interval
    with np.errstate(divide='ignore', invalid='ignore'):
        times = np.concatenate([-left[0] / left[1], -right[0] / right[1]], axis=1)
    dur = duration[:, None]
    times = np.where((times > 0.0) & (times < dur), times, dur)
    times.sort(axis=1)
    cuts = np.concatenate([np.zeros((rows, 1)), times, dur], axis=1)
    a_cut, b_cut = cuts[:, :-1], cuts[:, 1:]
    job_row, job_col = np.nonzero(b_cut > a_cut)
    a = a_cut[job_row, job_col]
    b = b_cut[job_row, job_col]
    mid = 0.5 * (a + b)
    # locate the root at each part's midpoint: the first breakpoint with F(b +) <= 0
    r_mid = right[0][job_row] + mid[:, None] * right[1][job_row]
    below = r_mid <= 0.0
    j = np.argmax(below, axis=1)
    found = below[np.arange(len(j)), j]
    l_mid = left[0][job_row, j] + mid * left[1][job_row, j]
    stick = found & (l_mid >= 0.0)
    piece = np.where(found, j, count + 1)
    value = np.zeros(len(a))
    if stick.any():
        s = np.flatnonzero(stick)
        value[s] = points[job_row[s], j[s]] * (b[s] - a[s])
    p = np.flatnonzero(~stick)
    if len(p):
        value[p] = _pieces(p, job_row, piece, a, b, points, first, last, weights,
                           (nc, pc, ma, mb, mc), (mm, mp), rates, count)
    return np.bincount(job_row, value, rows)


def _pieces(p, job_row, piece, a, b, points, first, last, weights, coef, mus, rates, count):
    """Integral of the root over each part on a piece: direct sums, adaptive Gauss."""
    nc, pc, ma, mb, mc = coef
    mm, mp = mus
    row = job_row[p]
    k = piece[p][:, None]
    negative = k <= first[row]
    positive = k > last[row]
    straddle = ~(negative | positive)
    coefficients = []
    for w in weights:
        wr = w[row]
        wn, wp, ws = wr * negative, wr * positive, wr * straddle
        coefficients.append((np.einsum('ij,ij->i', ws, ma[row]),
                             -mm[row, 0] * wn.sum(axis=1) - mp[row, 0] * wp.sum(axis=1)
                             + np.einsum('ij,ij->i', ws, mb[row]),
                             np.einsum('ij,ij->i', wn, nc[row])
                             + np.einsum('ij,ij->i', wp, pc[row])
                             + np.einsum('ij,ij->i', ws, mc[row])))
    kk = piece[p]
    low = np.where(kk > 0, points[row, np.maximum(kk - 1, 0)], -np.inf)
    high = np.where(kk < count + 1, points[row, np.minimum(kk, count)], np.inf)
    outer = (kk == 0) | (kk == count + 1)
    scale = np.abs(rates).sum(axis=1)[row] + 1e-300
    (a0, b0, c0), (a1, b1, c1) = coefficients
    return _adaptive(a[p], b[p], (a0, b0, c0, a1, b1, c1), low, high, outer, scale)


def _adaptive(start, stop, coefficients, low, high, outer, scale):
    """Gauss-Legendre 16 against 8 on each part, halving the parts that miss 1e-14."""
    result = np.zeros(len(start))
    owner = np.arange(len(start))
    a0, b0, c0, a1, b1, c1 = coefficients
    for level in range(_MAX_LEVELS):
        half = 0.5 * (stop - start)
        s = start[:, None] + half[:, None] * (_NODES[None, :] + 1.0)
        o = owner[:, None]
        u = _roots(a0[o] + s * a1[o], b0[o] + s * b1[o], c0[o] + s * c1[o],
                   low[o], high[o], outer[o])
        g16 = half * (u[:, :16] @ _W16)
        g8 = half * (u[:, 16:] @ _W8)
        error = np.abs(g16 - g8)
        good = error <= _RELATIVE * np.maximum(np.abs(g16), scale[owner] * (stop - start))
        if level == _MAX_LEVELS - 1:
            good[:] = True
        result += np.bincount(owner[good], g16[good], len(result))
        bad = ~good
        if not bad.any():
            break
        mid = 0.5 * (start[bad] + stop[bad])
        start = np.concatenate([start[bad], mid])
        stop = np.concatenate([mid, stop[bad]])
        owner = np.concatenate([owner[bad], owner[bad]])
    return result


def batch_cycle_displacements(strokes, frictions, rate: float) -> np.ndarray:
    """
    Return the displacement over one cycle of each stroke, as `crawler simulate` gives it.

    strokes: a sequence of strokes (any mix of kinds and N); frictions: one Friction, one
    per stroke, or an array (len(strokes), 4); rate: setpoints per second. Every cycle is
    the same number (the schedule sends the same table each cycle).
    """
    strokes = list(strokes)
    laws = law_array(frictions, len(strokes))
    out = np.empty(len(strokes))
    groups = {}
    for index, stroke in enumerate(strokes):
        groups.setdefault(stroke.n_segments, []).append(index)
    for members in groups.values():
        starts, ends, durations, owners, counts = [], [], [], [], []
        for index in members:
            schedule = Schedule.of(strokes[index], rate)
            n = schedule.samples
            following = np.roll(schedule.lengths, -1, axis=0)
            stamps = np.array([schedule.stamp_ns(j) for j in range(n + 1)], dtype=np.int64)
            starts.append(schedule.lengths)
            ends.append(following)
            durations.append(np.diff(stamps) / NS)
            owners.append(np.full(n, index))
            counts.append(n)
        steps = step(np.concatenate(starts), np.concatenate(ends),
                     np.concatenate(durations), laws[np.concatenate(owners)])
        offset = 0
        for index, n in zip(members, counts):
            # summed in order, as the simulator accumulates x1 (schedule.run_cycles)
            out[index] = np.cumsum(steps[offset:offset + n])[-1]
            offset += n
    return out
