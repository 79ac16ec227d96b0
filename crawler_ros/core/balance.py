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
and only the weights l_i(s) = l_i + s ldot_i move: F(u, s) = F0(u) + s F1(u). Both are
tabulated on the sorted breakpoints with cumulative sums (O(N log N)); the piece that
holds the root is then recomputed directly, segment by segment, so that rounding does
not accumulate across the body.
"""

import numpy as np

from .friction import Friction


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
        # +1: no resistance to motion towards +x; -1: none towards -x; 0: both resist
        self.free_side = (1 if friction.tau_plus == friction.mu_plus == 0.0 else
                          -1 if friction.tau_minus == friction.mu_minus == 0.0 else 0)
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
        if len(self.weights) == 1:
            left, right = self.left[0], self.right[0]
        else:
            left = self.left[0] + s * self.left[1]
            right = self.right[0] + s * self.right[1]
        if self.free_side:
            # F >= 0 (or <= 0) everywhere and 0 once every velocity is on the free side:
            # the least motion that balances is that extreme breakpoint, exactly
            return 'stick', (len(self.breakpoints) - 1 if self.free_side > 0 else 0)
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
    """Return the root of a u^2 + b u + c where it decreases, in a stable form."""
    disc = np.sqrt(np.maximum(b * b - 4.0 * a * c, 0.0))
    with np.errstate(divide='ignore', invalid='ignore'):
        return np.where(b <= 0.0, 2.0 * c / (disc - b), (-b - disc) / (2.0 * a))


def piece_root(force: PiecewiseForce, k: int, s, coefficients=None):
    """
    Root u(s) on piece k (s scalar or array), kept inside the piece.

    If F already has its sign at an end of the piece (the root is that end: a free
    side of the law makes F vanish from there on) the end is returned.
    """
    f0, f1 = coefficients if coefficients is not None else force.piece(k)
    s = np.asarray(s, dtype=float)
    a, b, c = (f0[i] + s * f1[i] for i in range(3))
    low, high = force.piece_interval(k)
    if k == 0 or k == len(force.breakpoints):
        u = np.where(b < 0.0, -c / np.where(b < 0.0, b, 1.0), low if k else high)
    else:
        u = decreasing_root(a, b, c)
    if np.isfinite(high):
        u = np.where((a * high + b) * high + c >= 0.0, high, u)
    if np.isfinite(low):
        u = np.where((a * low + b) * low + c <= 0.0, low, u)
    return np.clip(u, low, high)


def solve_velocity(lengths, rates, friction: Friction) -> float:
    """
    Return the left-end velocity u = x1dot with 0 in F(u), in closed form (2.6).

    Where a side of the law is frictionless the zero set of F is a half-line; the
    velocity then is its finite end (the least motion that balances).
    """
    lengths = np.asarray(lengths, dtype=float)
    force = PiecewiseForce(lengths, rates, friction, weights=(lengths,))
    where, index = force.locate()
    if where == 'stick':
        return float(force.breakpoints[index])
    coefficients = force.piece(index)[0]
    return float(piece_root(force, index, 0.0, (coefficients, np.zeros(3))))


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
