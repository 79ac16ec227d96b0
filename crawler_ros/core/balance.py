"""The exact force balance (2.6) of an N-segment affine crawler.

Segment i occupies arc-lengths [a_i, a_i + l_i] with a_i = l_1 + ... + l_{i-1}; with
left-end velocity u its material velocity is linear along it, from u + V_i to
u + V_{i+1}, V_i = ldot_1 + ... + ldot_{i-1} (2.5). Its friction force is l_i phi_i(u),
phi_i the mean of f over that velocity range. Where the range straddles 0, phi_i is the
divided difference of the antiderivative of f; so the total force

    F(u) = sum_i l_i phi_i(u)

is non-increasing and piecewise quadratic in u, with breakpoints at u = -V_k where a
joint is at rest, and a jump at a rigid segment at rest (f is set-valued at v = 0).

Within one setpoint interval the rates are constant, so V and the breakpoints are fixed
and only the weights l_i(s) = l_i + s ldot_i move: F(u, s) = F0(u) + s F1(u). Both are
tabulated on the sorted breakpoints with cumulative sums (O(N log N)); the piece that
holds the root is then recomputed directly, segment by segment, so that rounding does
not accumulate across the body.
"""

import numpy as np

from .friction import Friction


class PiecewiseForce:
    """F(u, s) = sum_i (l_i + s ldot_i) phi_i(u) for fixed rates ldot, tabulated."""

    def __init__(self, lengths, rates, friction: Friction):
        self.friction = friction
        self.lengths = np.asarray(lengths, dtype=float)
        self.rates = np.asarray(rates, dtype=float)
        offsets = np.concatenate([[0.0], np.cumsum(self.rates)])
        lo = np.minimum(offsets[:-1], offsets[1:])
        hi = np.maximum(offsets[:-1], offsets[1:])
        self.breakpoints, inverse = np.unique(-offsets, return_inverse=True)
        # segment i is on its negative branch for pieces <= first_i, straddles 0 on
        # pieces first_i+1 .. last_i and is on its positive branch after last_i
        self.first = inverse[np.where(offsets[:-1] >= offsets[1:], 0, 1) + np.arange(len(lo))]
        self.last = inverse[np.where(offsets[:-1] >= offsets[1:], 1, 0) + np.arange(len(lo))]
        self.coef = _branch_coefficients(lo, hi, friction)
        self._tabulate()

    def _tabulate(self):
        """Coefficients (a, b, c) of F0 and F1 on every piece, and F(b_k -), F(b_k +)."""
        pieces = len(self.breakpoints) + 1
        neg, mid, pos = self.coef
        self.table = []
        for weights in (self.lengths, self.rates):
            start = (weights[:, None] * neg).sum(axis=0)
            delta = np.zeros((pieces + 1, 3))
            np.add.at(delta, self.first + 1, weights[:, None] * (mid - neg))
            np.add.at(delta, self.last + 1, weights[:, None] * (pos - mid))
            self.table.append(start + np.cumsum(delta[:pieces], axis=0))
        b = self.breakpoints
        self.left = [_poly(t[:-1], b) for t in self.table]   # F(b_k -) = piece k at b_k
        self.right = [_poly(t[1:], b) for t in self.table]   # F(b_k +) = piece k+1 at b_k
        # the outer values decide the frictionless-side cases: take them exactly
        for which, piece, k in ((self.left, 0, 0), (self.right, pieces - 1, -1)):
            for w, coefficients in enumerate(self.piece(piece)):
                which[w][k] = _poly(coefficients, b[k])

    def piece(self, k: int):
        """Coefficients (a, b, c) of F0 and F1 on piece k, summed directly."""
        neg, mid, pos = self.coef
        branch = np.where(k <= self.first, 0, np.where(k <= self.last, 1, 2))
        chosen = np.choose(branch[:, None], (neg, mid, pos))
        return (self.lengths @ chosen, self.rates @ chosen)

    def locate(self, s: float):
        """Where the root is at time s: ('stick', j) at breakpoint j or ('piece', k)."""
        left = self.left[0] + s * self.left[1]
        right = self.right[0] + s * self.right[1]
        below = right <= 0.0
        if not below.any():
            return 'piece', len(self.breakpoints)
        j = int(np.argmax(below))
        return ('stick', j) if left[j] >= 0.0 else ('piece', j)

    def bounds(self, j: int, s: float):
        """F(b_j -, s) and F(b_j +, s), from the two adjacent pieces summed directly."""
        b = self.breakpoints[j]
        before, after = self.piece(j), self.piece(j + 1)
        return (_poly(before[0], b) + s * _poly(before[1], b),
                _poly(after[0], b) + s * _poly(after[1], b))

    def events(self, duration: float) -> np.ndarray:
        """Times in (0, duration) where the root may enter or leave a breakpoint."""
        times = []
        for f0, f1 in ((self.left[0], self.left[1]), (self.right[0], self.right[1])):
            with np.errstate(divide='ignore', invalid='ignore'):
                t = -f0 / f1
            times.append(t[np.isfinite(t) & (t > 0.0) & (t < duration)])
        return np.unique(np.concatenate(times))

    def piece_interval(self, k: int):
        b = self.breakpoints
        return (b[k - 1] if k > 0 else -np.inf, b[k] if k < len(b) else np.inf)


def _branch_coefficients(lo, hi, friction: Friction):
    """Coefficients (a, b, c) of phi_i = a u^2 + b u + c on its three branches."""
    tm, tp, mm, mp = (friction.tau_minus, friction.tau_plus,
                      friction.mu_minus, friction.mu_plus)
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
    """The root of a u^2 + b u + c where the quadratic decreases, in a stable form."""
    disc = np.sqrt(np.maximum(b * b - 4.0 * a * c, 0.0))
    with np.errstate(divide='ignore', invalid='ignore'):
        return np.where(b <= 0.0, 2.0 * c / (disc - b), (-b - disc) / (2.0 * a))


def piece_root(force: PiecewiseForce, k: int, s, coefficients=None):
    """Root u(s) on piece k (s scalar or array), clipped into the piece."""
    f0, f1 = coefficients if coefficients is not None else force.piece(k)
    s = np.asarray(s, dtype=float)
    a, b, c = (f0[i] + s * f1[i] for i in range(3))
    low, high = force.piece_interval(k)
    if k == 0 or k == len(force.breakpoints):
        u = np.where(b < 0.0, -c / np.where(b < 0.0, b, 1.0), low if k else high)
    else:
        u = decreasing_root(a, b, c)
    return np.clip(u, low, high)


def solve_velocity(lengths, rates, friction: Friction) -> float:
    """The left-end velocity u = x1dot with 0 in F(u), in closed form (2.6).

    Where a side of the law is frictionless the zero set of F is a half-line; the
    velocity then is its finite end (the least motion that balances).
    """
    force = PiecewiseForce(lengths, rates, friction)
    where, index = force.locate(0.0)
    if where == 'stick':
        return float(force.breakpoints[index])
    return float(piece_root(force, index, 0.0))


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
