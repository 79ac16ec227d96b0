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
Closed forms of Gidoni, Noselli, DeSimone (2014), one function per equation, and predict().

Symbols are the paper's: tau_minus, tau_plus, mu_minus, mu_plus (2.1), alpha, beta (sec. 3.1),
delta, lam, h (sec. 3.3), epsilon, c, L (sec. 4). Displacements are of the left end x1 over
one period. Where a printed formula is wrong or numerically fragile the function implements
the right or stable form and its docstring says what the paper prints (see docs/paper-notes.md).

The core does not assume the orientation (3.13); the breather formulas here hold for either
orientation, and predict() also reaches them through the mirrored problem where the paper's
derivation assumes (3.13), so that a test can check both routes agree.
"""

from dataclasses import dataclass
import math
from typing import Callable, Optional, Sequence, Tuple

import numpy as np

from .arrays import FloatOrArray
from .friction import Friction
from .strokes import Breathing, ConstantLength, Polygon, SquareWave, Stroke

Legs = Tuple[float, float, float, float]

# ----------------------------------------------------------------------------------------
# Section 3.1: breathers, Table 1 and (3.5)-(3.17)
# ----------------------------------------------------------------------------------------


def eq_3_5(ldot: float, friction: Friction) -> Tuple[float, float, float, float]:
    """(tau_1, mu_1, tau_2, mu_2) of (3.5): the law left and right of the rest point s_bar."""
    tm, tp, mm, mp = _law(friction)
    if ldot > 0.0:
        return tm, mm, -tp, mp
    return -tp, mp, tm, mm


def eq_3_7(x1dot: float, ldot: float, tau_1: float, mu_1: float, tau_2: float,
           mu_2: float) -> float:
    """Residual of the quadratic (3.7) for x1dot (zero at the balance), ldot != 0."""
    return ((mu_1 - mu_2) / (2.0 * ldot) * x1dot ** 2
            + ((tau_2 - tau_1) / ldot - mu_2) * x1dot - 0.5 * mu_2 * ldot + tau_2)


def eq_3_8(ldot: float, tau_1: float, tau_2: float, mu: float) -> float:
    """(3.8): x1dot for mu_1 = mu_2 = mu, as printed."""
    return -(1.0 + (tau_1 + tau_2) / (tau_2 - tau_1 - mu * ldot)) * 0.5 * ldot


def eq_3_9(ldot: float, tau_1: float, tau_2: float, mu_1: float, mu_2: float) -> float:
    """(3.9): discriminant of (3.7) (times 1, i.e. b^2 - 4ac with a = (mu_1 - mu_2)/(2 ldot))."""
    return (mu_1 * mu_2 + (tau_2 - tau_1) ** 2 / ldot ** 2
            + 2.0 / ldot * (mu_2 * tau_1 - mu_1 * tau_2))


def eq_3_10(ldot: float, tau_1: float, tau_2: float, mu_1: float, mu_2: float,
            sign: int = -1) -> float:
    """
    (3.10): the two roots x1dot^+- [m/s] of (3.7), as printed (mu_1 != mu_2); sign=-1 is x1dot^-.

    The admissible root is x1dot^- for every law and both signs of ldot (3.11)-(3.12).
    The printed form cancels when mu_1 ~ mu_2 or tau/|ldot| >> mu; table1_velocity is
    the same root in a form without cancellation.
    """
    disc = eq_3_9(ldot, tau_1, tau_2, mu_1, mu_2)
    return (mu_2 + (tau_1 - tau_2) / ldot + sign * np.sqrt(disc)) / (mu_1 - mu_2) * ldot


def eq_3_12(ldot: float, tau_1: float, tau_2: float, mu_1: float,
            mu_2: float) -> Tuple[float, float]:
    """
    Bounds (lower, upper) on the discriminant Delta of (3.9), corrected.

    The paper prints (min{mu_1, mu_2} + (tau_1 - tau_2)/l)^2 < Delta < (max + (tau_1 -
    tau_2)/l)^2 with l the length; it must be /ldot: (tau_1 - tau_2)/l has the wrong
    dimension, and Delta - (mu_k + a)^2 = (mu_j - mu_k)(mu_k + 2 tau_k'/|ldot|) with
    a = (tau_1 - tau_2)/ldot (k != j), which gives the bounds exactly with /ldot.
    """
    a = (tau_1 - tau_2) / ldot
    return (min(mu_1, mu_2) + a) ** 2, (max(mu_1, mu_2) + a) ** 2


def _law(friction: Friction) -> Tuple[float, float, float, float]:
    return friction.tau_minus, friction.tau_plus, friction.mu_minus, friction.mu_plus


def _table1_branches(speed: FloatOrArray,
                     friction: Friction) -> Tuple[FloatOrArray, FloatOrArray]:
    """
    x1dot on elongation and on contraction at |ldot| = speed >= 0, without cancellation.

    The root x1dot^- of (3.10) rationalised: with T = tau_- + tau_+ and
    R = |ldot| sqrt(Delta) = sqrt(mu_- mu_+ ldot^2 + T^2 + 2|ldot|(mu_- tau_+ + mu_+ tau_-)),
    elongation: x1dot = -|ldot| (mu_+ |ldot| + 2 tau_+) / (mu_+ |ldot| + T + R),
    contraction: x1dot = +|ldot| (mu_- |ldot| + 2 tau_-) / (mu_- |ldot| + T + R).
    Every term is >= 0, so nothing cancels; it equals both columns of Table 1 and holds
    with or without the orientation (3.13). A zero denominator (Newtonian with one mu = 0)
    is the limit 0.
    """
    tm, tp, mm, mp = _law(friction)
    x = np.asarray(speed, dtype=float)
    total = tm + tp
    root = np.sqrt(mm * mp * x * x + total * total + 2.0 * x * (mm * tp + mp * tm))
    den_e = mp * x + total + root
    den_c = mm * x + total + root
    ext = np.where(den_e > 0.0, -x * (mp * x + 2.0 * tp) / np.where(den_e > 0.0, den_e, 1.0),
                   0.0)
    con = np.where(den_c > 0.0, x * (mm * x + 2.0 * tm) / np.where(den_c > 0.0, den_c, 1.0),
                   0.0)
    return ext, con


def table1_velocity(ldot: FloatOrArray, friction: Friction) -> FloatOrArray:
    """
    Table 1: velocity x1dot [m/s] of a breather's left end at length rate ldot (scalar or array).

    Both columns and the general Bingham case: the root x1dot^- of (3.7) selected by
    (3.11), in the stable form of _table1_branches. ldot = 0 gives 0. Depends on ldot
    only (not on l), and is invariant under scaling the law.
    """
    rate = np.asarray(ldot, dtype=float)
    ext, con = _table1_branches(np.abs(rate), friction)
    out = np.where(rate > 0.0, ext, np.where(rate < 0.0, con, 0.0))
    return float(out) if out.ndim == 0 else out


def table1_printed(ldot: float, friction: Friction) -> float:
    """Evaluate Table 1 as printed (left column if mu_- = mu_+, else right); cross-checks."""
    tm, tp, mm, mp = _law(friction)
    x = abs(ldot)
    if ldot == 0.0:
        return 0.0
    if mm == mp:
        ratio = (tm - tp) / (tm + tp + mm * x)
        return (ratio - 1.0) * 0.5 * x if ldot > 0.0 else (ratio + 1.0) * 0.5 * x
    total = tm + tp
    root = math.sqrt(mm * mp + total ** 2 / x ** 2 + 2.0 / x * (mm * tp + mp * tm))
    first = mp if ldot > 0.0 else mm
    return (first + total / x - root) / (mm - mp) * x


def eq_3_14(ldot: FloatOrArray, alpha: float) -> FloatOrArray:
    """(3.14), dry friction: x1dot [m/s] = -(1 - alpha) ldot (elongation), else -alpha ldot."""
    rate = np.asarray(ldot, dtype=float)
    out = np.where(rate > 0.0, -(1.0 - alpha) * rate, -alpha * rate)
    return float(out) if out.ndim == 0 else out


def eq_3_15(delta: float, alpha: float) -> float:
    """(3.15), dry friction: (2 alpha - 1) |delta| per breathing cycle (either sign of delta)."""
    return (2.0 * alpha - 1.0) * abs(delta)


def _beta_weights(beta: float) -> Tuple[float, float]:
    """(1/(beta + 1), beta/(beta + 1)), finite for beta = inf (mu_+ = 0)."""
    if math.isinf(beta):
        return 0.0, 1.0
    return 1.0 / (beta + 1.0), beta / (beta + 1.0)


def eq_3_16(ldot: FloatOrArray, beta: float) -> FloatOrArray:
    """(3.16), Newtonian: x1dot = -ldot/(beta+1) on elongation, -beta ldot/(beta+1) else."""
    ext, con = _beta_weights(beta)
    rate = np.asarray(ldot, dtype=float)
    out = np.where(rate > 0.0, -ext * rate, -con * rate)
    return float(out) if out.ndim == 0 else out


def eq_3_17(delta: float, beta: float) -> float:
    """
    (3.17), Newtonian: (beta - 1)/(beta + 1) |delta| per breathing cycle.

    The text after it says the limit is tau_-/tau_+ -> infinity; it is mu_-/mu_+ -> infinity
    (beta = sqrt(mu_-/mu_+); the tau vanish in the Newtonian case).
    """
    ext, con = _beta_weights(beta)
    return (con - ext) * abs(delta)


def _gauss_legendre(fun: Callable[[np.ndarray], np.ndarray], a: float, b: float, scale: float,
                    depth: int = 0) -> float:
    """Adaptive Gauss-Legendre (20 vs 40 nodes) to ~1e-13 relative of max(|I|, scale (b-a))."""
    def rule(n: int) -> float:
        """Gauss-Legendre with n nodes on [a, b]."""
        x, w = _NODES[n]
        half = 0.5 * (b - a)
        return half * float(w @ fun(a + half * (x + 1.0)))
    coarse, fine = rule(20), rule(40)
    if abs(fine - coarse) <= 1e-13 * max(abs(fine), scale * (b - a)) or depth >= 40:
        return fine
    mid = 0.5 * (a + b)
    return (_gauss_legendre(fun, a, mid, scale, depth + 1)
            + _gauss_legendre(fun, mid, b, scale, depth + 1))


_NODES = {n: np.polynomial.legendre.leggauss(n) for n in (20, 40)}


def breathing_displacement(delta: float, period: float, friction: Friction) -> float:
    """
    Table 1 integrated over l(t) = L + delta sin^2(pi t/T): one cycle, any Bingham law.

    x1dot depends only on ldot = (pi delta/T) sin(2 pi t/T), so with A = pi |delta|/T the
    cycle is (T/pi) int_0^{pi/2} [x1dot_ext + x1dot_con](A sin theta) d theta, the same for
    either sign of delta (extension or contraction first). Reduces to (3.15), (3.17).
    """
    amplitude = math.pi * abs(delta) / period

    def both(theta: np.ndarray) -> np.ndarray:
        """x1dot [m/s] on extension plus on contraction at |ldot| = A sin theta."""
        ext, con = _table1_branches(amplitude * np.sin(theta), friction)
        return ext + con
    return period / math.pi * _gauss_legendre(both, 0.0, 0.5 * math.pi, amplitude)


# ----------------------------------------------------------------------------------------
# Section 3.3: the composite stride A -> B -> C -> D -> A
# ----------------------------------------------------------------------------------------


def eq_3_25(delta: float, lam: float, h: float, alpha: float) -> Legs:
    """
    (3.25), dry friction: the four legs (AB, BC, CD, DA) [m] of the composite stride.

    AB and CD keep l_1 + l_2 fixed: (3.14) on the first segment (ldot_1 = -delta, h delta);
    BC and DA satisfy (3.2): (3.14) on the whole body (ldot = +-(h - 1)(2 lam + delta)).
    (3.14) holds for any alpha, so these do not need the orientation (3.13).
    """
    return (alpha * delta,
            -(1.0 - alpha) * (h - 1.0) * (2.0 * lam + delta),
            -(1.0 - alpha) * h * delta,
            -alpha * (1.0 - h) * (2.0 * lam + delta))


def eq_3_26(delta: float, lam: float, h: float, alpha: float) -> float:
    """(3.26), dry friction: net displacement of the composite stride."""
    return (alpha * (4.0 * lam * (h - 1.0) + delta * (3.0 * h - 1.0))
            - 2.0 * lam * (h - 1.0) - delta * (2.0 * h - 1.0))


def eq_3_27(delta: float, lam: float, h: float, alpha: float) -> Tuple[bool, float]:
    """
    (3.27): (negative, threshold): (3.26) < 0 iff 2 alpha - 1 < threshold < 1/3.

    threshold = 1/(4 lam/delta + (3h - 1)/(h - 1)); the condition is necessary and
    sufficient (the paper says 'only if').
    """
    threshold = 1.0 / (4.0 * lam / delta + (3.0 * h - 1.0) / (h - 1.0))
    return bool(2.0 * alpha - 1.0 < threshold), threshold


def eq_3_28(delta: float, lam: float, h: float, beta: float) -> Legs:
    """(3.28), Newtonian: the four legs (AB, BC, CD, DA) [m] of the composite stride, by (3.16)."""
    ext, con = _beta_weights(beta)
    return (con * delta,
            -ext * (h - 1.0) * (2.0 * lam + delta),
            -ext * h * delta,
            -con * (1.0 - h) * (2.0 * lam + delta))


def eq_3_29(delta: float, lam: float, h: float, beta: float) -> float:
    """(3.29), Newtonian: net displacement of the composite stride."""
    ext, con = _beta_weights(beta)
    return (con * (2.0 * lam * (h - 1.0) + delta * h)
            - ext * (2.0 * lam * (h - 1.0) + delta * (2.0 * h - 1.0)))


def eq_3_30(delta: float, lam: float, h: float, beta: float) -> Tuple[bool, float]:
    """(3.30): (negative, threshold): (3.29) < 0 iff beta - 1 < threshold < 1."""
    threshold = 1.0 / (2.0 * lam / delta + h / (h - 1.0))
    return bool(beta - 1.0 < threshold), threshold


def composite_stride_legs(delta: float, lam: float, h: float, durations: Sequence[float],
                          friction: Friction) -> Legs:
    """
    Give the four legs [m] of (3.25) for any Bingham law: Table 1 at each leg's rate.

    AB, CD use the first segment's rate ldot_1 = -delta/t_AB, h delta/t_CD; BC, DA the
    total length rate +-(h - 1)(2 lam + delta)/t. Exact: x1dot depends on the rate only.
    """
    t_ab, t_bc, t_cd, t_da = (float(t) for t in durations)
    grow = (h - 1.0) * (2.0 * lam + delta)
    rates = (-delta / t_ab, grow / t_bc, h * delta / t_cd, -grow / t_da)
    times = (t_ab, t_bc, t_cd, t_da)
    return tuple(table1_velocity(r, friction) * t for r, t in zip(rates, times))


# ----------------------------------------------------------------------------------------
# Section 4.1: stick-slip square waves
# ----------------------------------------------------------------------------------------


def eq_4_6(t: FloatOrArray, delta: float, epsilon: float, c: float) -> FloatOrArray:
    """(4.6): x1dot [m/s] = -epsilon c for t in [0, delta/c), 0 for the rest of the period."""
    t = np.asarray(t, dtype=float)
    out = np.where((t >= 0.0) & (t < delta / c), -epsilon * c, 0.0)
    return float(out) if out.ndim == 0 else out


def eq_4_7(delta: float, epsilon: float) -> float:
    """(4.7): stick-slip displacement -epsilon delta per period."""
    return -epsilon * delta


def eq_4_9(L: float, epsilon: float, c: float, tau_minus: float, tau_plus: float,  # noqa: N803
           mu_minus: float) -> float:
    """(4.9): delta_plus_max, the widest extension wave (epsilon > 0) that sticks and slips."""
    if tau_plus == 0.0:
        return 0.0
    return tau_plus * L / ((tau_minus + mu_minus * epsilon * c) * (1.0 + epsilon) + tau_plus)


def eq_4_10(L: float, epsilon: float, c: float, tau_minus: float, tau_plus: float,  # noqa: N803
            mu_plus: float) -> float:
    """(4.10): delta_minus_max, the widest contraction wave (-1 < epsilon < 0) in stick-slip."""
    if tau_minus == 0.0:
        return 0.0
    return tau_minus * L / ((tau_plus - mu_plus * epsilon * c) * (1.0 + epsilon) + tau_minus)


def eq_4_11(L: float, epsilon: float, alpha: float) -> float:  # noqa: N803
    """(4.11), dry friction: -epsilon delta_max, the largest stick-slip displacement."""
    if epsilon > 0.0:
        return -epsilon * (1.0 - alpha) / (1.0 + epsilon * alpha) * L
    return -epsilon * alpha / (1.0 + epsilon * (1.0 - alpha)) * L


# ----------------------------------------------------------------------------------------
# Section 4.2: sliding square waves. Extension waves (epsilon > 0) as printed; contraction
# waves by the full swap (tau_-, mu_-) <-> (-tau_+, mu_+), see contraction_swap().
# ----------------------------------------------------------------------------------------


def contraction_swap(tau_minus: float, tau_plus: float, mu_minus: float,
                     mu_plus: float) -> Tuple[float, float, float, float]:
    """
    Swap the law for the extension-wave formulas (4.12)-(4.22) to serve a contraction wave.

    The paper says 'replace tau_- with -tau_+ and mu_- with mu_+'; that is half the swap.
    With epsilon < 0 the deformed part slides forward and the rest backward, so the force
    balance of stage a reads (4.12) with (tau_-, mu_-, tau_+, mu_+) -> (-tau_+, mu_+,
    -tau_-, mu_-): tau_+ and mu_+ must be replaced too. The paper's own (4.23) and the
    'beta -> 1/beta' rule for (4.24) are the full swap (the half swap gives beta = 1).
    Returns (tau_minus', tau_plus', mu_minus', mu_plus').
    """
    return -tau_plus, -tau_minus, mu_plus, mu_minus


def eq_4_13(t: FloatOrArray, L: float, epsilon: float, c: float,  # noqa: N803
            tau_minus: float, tau_plus: float,
            mu_minus: float, mu_plus: float) -> FloatOrArray:
    """(4.13): x1dot [m/s] in stage a, t in (0, delta/c), sliding extension wave."""
    y = c * np.asarray(t, dtype=float)
    return ((tau_minus * (1.0 + epsilon) * y - (tau_plus + mu_plus * epsilon * c) * (L - y))
            / (mu_minus * (1.0 + epsilon) * y + mu_plus * (L - y)))


def sliding_delta_max(L: float, epsilon: float, c: float,  # noqa: N803
                      tau_minus: float, tau_plus: float, mu_minus: float,
                      mu_plus: float) -> float:
    """
    Give the bound on delta of (4.14) (epsilon > 0) or (4.23) (epsilon < 0); 0 if none.

    0 when the yield stress that must vanish does not (tau_+ for extension, tau_- for
    contraction waves) or when the friction that must resist is zero (mu_+, resp. mu_-).
    """
    if epsilon < 0.0:
        tau_minus, tau_plus, mu_minus, mu_plus = contraction_swap(tau_minus, tau_plus,
                                                                  mu_minus, mu_plus)
    if tau_plus != 0.0 or mu_plus == 0.0:
        return 0.0
    return mu_plus * epsilon * c * L / (mu_plus * epsilon * c + tau_minus * (1.0 + epsilon))


def eq_4_14(delta: float, L: float, epsilon: float, c: float, tau_minus: float,  # noqa: N803
            tau_plus: float, mu_plus: float) -> bool:
    """
    (4.14): an extension wave (epsilon > 0) slides iff tau_+ = 0 and delta < bound.

    Necessary and sufficient for x1dot in (-epsilon c, 0) in stage a and in (0, epsilon c)
    in stages b and c (each stage gives the same bound); mu_+ != 0 follows (Table 2).
    """
    bound = sliding_delta_max(L, epsilon, c, tau_minus, tau_plus, 0.0, mu_plus)
    return bool(epsilon > 0.0 and 0.0 < delta < bound)


def eq_4_23(delta: float, L: float, epsilon: float, c: float, tau_minus: float,  # noqa: N803
            tau_plus: float, mu_minus: float) -> bool:
    """(4.23): a contraction wave (-1 < epsilon < 0) slides iff tau_- = 0 and delta < bound."""
    bound = sliding_delta_max(L, epsilon, c, tau_minus, tau_plus, mu_minus, 0.0)
    return bool(-1.0 < epsilon < 0.0 and 0.0 < delta < bound)


def _z_minus_log1p_over_z2(z: FloatOrArray) -> FloatOrArray:
    """(z - log(1 + z))/z^2 for z > -1, continuous at z = 0 (series below |z| = 0.05)."""
    z = np.asarray(z, dtype=float)
    small = np.abs(z) < 0.05
    zs = np.where(small, z, 0.0)
    series = np.zeros_like(zs)
    for n in range(24, -1, -1):     # sum_n (-z)^n/(n + 2), Horner, error < 0.05^25
        series = 1.0 / (n + 2) - zs * series
    zb = np.where(small, 1.0, z)
    direct = (zb - np.log1p(zb)) / (zb * zb)
    out = np.where(small, series, direct)
    return float(out) if out.ndim == 0 else out


def _sliding_terms(delta: float, L: float, epsilon: float, c: float,  # noqa: N803
                   tau_minus: float,
                   mu_minus: float, mu_plus: float) -> Tuple[float, float, float]:
    """
    (G, z, Delta x1^c) of the stable sliding forms.

    G = (tau_- + mu_- epsilon c)(1 + epsilon), k = (1 + epsilon) mu_- - mu_+,
    z = k delta/(mu_+ L) > -1; then Delta x1^c = G delta^2 g(z)/(c mu_+ L) with
    g(z) = (z - log1p(z))/z^2, and Delta x1^a = -epsilon delta + Delta x1^c.
    """
    k = (1.0 + epsilon) * mu_minus - mu_plus
    z = k * delta / (mu_plus * L)
    g_term = (tau_minus + mu_minus * epsilon * c) * (1.0 + epsilon)
    return g_term, z, g_term * delta ** 2 * _z_minus_log1p_over_z2(z) / (c * mu_plus * L)


def eq_4_15(delta: float, L: float, epsilon: float, c: float, tau_minus: float,  # noqa: N803
            mu_minus: float, mu_plus: float) -> float:
    """
    (4.15): Delta x1^a, stage a of a sliding extension wave, in a stable form.

    The paper prints A delta/(c k) + L (1 + eps) (tau_- + mu_- eps c) mu_+ ln[L mu_+/(delta
    (1 + eps) mu_- + (L - delta) mu_+)]/(c k^2), k = (1 + eps) mu_- - mu_+, whose two terms
    cancel as k -> 0; rewritten as -eps delta + G delta^2 g(z)/(c mu_+ L) (equal, and
    continuous into (4.15*) at k = 0).
    """
    return -epsilon * delta + _sliding_terms(delta, L, epsilon, c, tau_minus, mu_minus,
                                             mu_plus)[2]


def eq_4_15_printed(delta: float, L: float, epsilon: float, c: float,  # noqa: N803
                    tau_minus: float,
                    mu_minus: float, mu_plus: float) -> float:
    """(4.15) exactly as printed (cancels catastrophically near (1 + eps) mu_- = mu_+)."""
    k = (1.0 + epsilon) * mu_minus - mu_plus
    log = math.log(L * mu_plus / (delta * (1.0 + epsilon) * mu_minus + (L - delta) * mu_plus))
    return (delta * ((1.0 + epsilon) * tau_minus + mu_plus * epsilon * c) / (c * k)
            + L * (1.0 + epsilon) * (tau_minus + mu_minus * epsilon * c) * mu_plus
            / (c * k * k) * log)


def eq_4_15_star(delta: float, L: float, epsilon: float, c: float, tau_minus: float,  # noqa: N803
                 mu_plus: float) -> float:
    """(4.15*), footnote 2: Delta x1^a for (1 + epsilon) mu_- = mu_+."""
    return (-epsilon * delta + delta ** 2 * epsilon / (2.0 * L)
            + delta ** 2 * (1.0 + epsilon) * tau_minus / (2.0 * L * mu_plus * c))


def eq_4_17(delta: float, L: float, epsilon: float, c: float, tau_minus: float,  # noqa: N803
            tau_plus: float, mu_minus: float, mu_plus: float) -> float:
    """(4.17): x1dot in stage b, t in [delta/c, L/c) (constant)."""
    return (((tau_minus + mu_minus * epsilon * c) * (1.0 + epsilon) * delta
             - tau_plus * (L - delta))
            / (mu_minus * (1.0 + epsilon) * delta + mu_plus * (L - delta)))


def eq_4_18(delta: float, L: float, epsilon: float, c: float, tau_minus: float,  # noqa: N803
            mu_minus: float, mu_plus: float) -> float:
    """(4.18): Delta x1^b = (4.17) (with tau_+ = 0) times (L - delta)/c."""
    return (delta * (L - delta) * (tau_minus + mu_minus * epsilon * c) * (1.0 + epsilon)
            / (delta * (1.0 + epsilon) * mu_minus * c + (L - delta) * mu_plus * c))


def eq_4_20(t: FloatOrArray, delta: float, L: float, epsilon: float, c: float,  # noqa: N803
            tau_minus: float,
            tau_plus: float, mu_minus: float, mu_plus: float) -> FloatOrArray:
    """(4.20): x1dot [m/s] in stage c, t in [L/c, (L + delta)/c)."""
    y = c * np.asarray(t, dtype=float)
    wave = L - y + delta
    return (((tau_minus + mu_minus * epsilon * c) * (1.0 + epsilon) * wave
             - tau_plus * (y - delta))
            / (mu_minus * (1.0 + epsilon) * wave + mu_plus * (y - delta)))


def eq_4_21(delta: float, L: float, epsilon: float, c: float, tau_minus: float,  # noqa: N803
            mu_minus: float, mu_plus: float) -> float:
    """(4.21): Delta x1^c, stage c, in the stable form G delta^2 g(z)/(c mu_+ L) (see eq_4_15)."""
    return _sliding_terms(delta, L, epsilon, c, tau_minus, mu_minus, mu_plus)[2]


def eq_4_21_printed(delta: float, L: float, epsilon: float, c: float,  # noqa: N803
                    tau_minus: float,
                    mu_minus: float, mu_plus: float) -> float:
    """(4.21) exactly as printed (cancels catastrophically near (1 + eps) mu_- = mu_+)."""
    k = (1.0 + epsilon) * mu_minus - mu_plus
    g_term = (tau_minus + mu_minus * epsilon * c) * (1.0 + epsilon)
    log = math.log(L * mu_plus / ((1.0 + epsilon) * delta * mu_minus + (L - delta) * mu_plus))
    return delta * g_term / (c * k) + L * g_term * mu_plus / (c * k * k) * log


def eq_4_21_star(delta: float, L: float, epsilon: float, c: float, tau_minus: float,  # noqa: N803
                 mu_plus: float) -> float:
    """(4.21*), footnote 2: Delta x1^c for (1 + epsilon) mu_- = mu_+."""
    return (delta ** 2 * epsilon / (2.0 * L)
            + delta ** 2 * (1.0 + epsilon) * tau_minus / (2.0 * L * mu_plus * c))


def eq_4_22(delta: float, L: float, epsilon: float, c: float, tau_minus: float,  # noqa: N803
            mu_minus: float, mu_plus: float) -> float:
    """
    (4.22): sliding displacement per period, (4.15) + (4.18) + (4.21), stable.

    -eps delta + 2 G delta^2 g(z)/(c mu_+ L) + (4.18): equal to the printed (4.22) away
    from k = (1 + eps) mu_- - mu_+ = 0 and continuous (to rounding) into (4.22*) at k = 0.
    For a contraction wave pass the law through contraction_swap() first.
    """
    return (eq_4_15(delta, L, epsilon, c, tau_minus, mu_minus, mu_plus)
            + eq_4_18(delta, L, epsilon, c, tau_minus, mu_minus, mu_plus)
            + eq_4_21(delta, L, epsilon, c, tau_minus, mu_minus, mu_plus))


def eq_4_22_printed(delta: float, L: float, epsilon: float, c: float,  # noqa: N803
                    tau_minus: float,
                    mu_minus: float, mu_plus: float) -> float:
    """(4.22) exactly as printed (cancels catastrophically near (1 + eps) mu_- = mu_+)."""
    k = (1.0 + epsilon) * mu_minus - mu_plus
    g_term = (tau_minus + mu_minus * epsilon * c) * (1.0 + epsilon)
    log = math.log(L * mu_plus / (delta * (1.0 + epsilon) * mu_minus + (L - delta) * mu_plus))
    return (delta * epsilon * ((1.0 + epsilon) * mu_minus + mu_plus) / k
            + 2.0 * delta * (1.0 + epsilon) * tau_minus / (c * k)
            + eq_4_18(delta, L, epsilon, c, tau_minus, mu_minus, mu_plus)
            + 2.0 * L * g_term * mu_plus / (c * k * k) * log)


def eq_4_22_star(delta: float, L: float, epsilon: float, c: float, tau_minus: float,  # noqa: N803
                 mu_minus: float, mu_plus: float) -> float:
    """(4.22*), footnote 2: the sliding displacement for (1 + epsilon) mu_- = mu_+."""
    return (-epsilon * delta + delta ** 2 * epsilon / L
            + delta ** 2 * (1.0 + epsilon) * tau_minus / (L * mu_plus * c)
            + eq_4_18(delta, L, epsilon, c, tau_minus, mu_minus, mu_plus))


def eq_4_24(delta: float, L: float, epsilon: float, beta: float) -> float:  # noqa: N803
    """
    (4.24), Newtonian: sliding displacement; contraction waves (epsilon < 0) use 1/beta.

    Stable form of the printed formula (its first and last terms cancel as
    (1 + eps) beta^2 -> 1): -eps delta + 2 eps (1 + eps) b delta^2 g(z)/L + middle term,
    b = beta^2 (1/beta^2 for epsilon < 0), z = ((1 + eps) b - 1) delta/L.
    """
    b = beta ** 2 if epsilon > 0.0 else beta ** -2
    return eq_4_22(delta, L, epsilon, 1.0, 0.0, b, 1.0)


def eq_4_24_printed(delta: float, L: float, epsilon: float,  # noqa: N803
                    beta: float) -> float:
    """(4.24) exactly as printed (with beta -> 1/beta for epsilon < 0)."""
    b = beta ** 2 if epsilon > 0.0 else beta ** -2
    k = (1.0 + epsilon) * b - 1.0
    return (delta * epsilon * ((1.0 + epsilon) * b + 1.0) / k
            + delta * (L - delta) * (1.0 + epsilon) * epsilon * b
            / (delta * (1.0 + epsilon) * b + (L - delta))
            + 2.0 * L * (1.0 + epsilon) * epsilon * b / k ** 2
            * math.log(L / (delta * (1.0 + epsilon) * b + (L - delta))))


def sliding_displacement(delta: float, L: float, epsilon: float, c: float,  # noqa: N803
                         friction: Friction) -> float:
    """(4.22) for extension waves, and for contraction waves through contraction_swap()."""
    law = _law(friction)
    if epsilon < 0.0:
        law = contraction_swap(*law)
    tau_minus, _, mu_minus, mu_plus = law
    return eq_4_22(delta, L, epsilon, c, tau_minus, mu_minus, mu_plus)


def sliding_beyond_bound(L: float, epsilon: float, c: float,  # noqa: N803
                         friction: Friction) -> float:
    """
    Not in the paper: a wave wider than the sliding bound of (4.14)/(4.23) (same law).

    With tau_+ = 0 (extension; tau_- = 0 for contraction) and delta past the bound b, the
    deformed part anchors (x1dot = 0) once it is wider than b in stage a, the undeformed
    parts slide at epsilon c through stage b and until it is narrower than b in stage c.
    The stage velocities (4.13), (4.20) do not depend on delta, so the cycle gives
    (4.15)(b) + (4.21)(b) + epsilon (L - b) = (4.22) at delta = b, whatever delta in (b, L).
    predict() does not use it (regime 'none'); test_theory checks it by simulation.
    """
    tm, tp, mm, mp = _law(friction)
    bound = sliding_delta_max(L, epsilon, c, tm, tp, mm, mp)
    return sliding_displacement(bound, L, epsilon, c, friction)


def dry_wave_beyond_stick_slip(L: float, epsilon: float, c: float, tau_minus: float,  # noqa: N803
                               tau_plus: float) -> float:
    """
    Not in the paper: dry friction, a square wave wider than delta_max of (4.9)/(4.10).

    Stick-slip while the deformed part is narrower than delta_max, anchored deformed part
    (the rest slides at epsilon c) while it is wider: epsilon (L - 2 delta_max) per period
    for every delta in (delta_max, L): the displacement jumps at delta_max, from
    -epsilon delta_max to this, of the other sign when delta_max < L/2 (as for alpha = 1/2).
    """
    if epsilon > 0.0:
        bound = eq_4_9(L, epsilon, c, tau_minus, tau_plus, 0.0)
    else:
        bound = eq_4_10(L, epsilon, c, tau_minus, tau_plus, 0.0)
    return epsilon * (L - 2.0 * bound)


def table2_regime(epsilon: float, delta: float, L: float, c: float,  # noqa: N803
                  friction: Friction) -> str:
    """
    Table 2: 'stick-slip', 'sliding' or 'none' for a square wave (continuum).

    Stick-slip: delta <= delta_max of (4.9)/(4.10), tau_+ (resp. tau_-) != 0. Sliding:
    (4.14)/(4.23). They exclude each other; 'none' is the paper's blank (a mixed motion).
    """
    tm, tp, mm, mp = _law(friction)
    if epsilon > 0.0:
        if tp != 0.0 and delta <= eq_4_9(L, epsilon, c, tm, tp, mm):
            return 'stick-slip'
        if eq_4_14(delta, L, epsilon, c, tm, tp, mp):
            return 'sliding'
    else:
        if tm != 0.0 and delta <= eq_4_10(L, epsilon, c, tm, tp, mp):
            return 'stick-slip'
        if eq_4_23(delta, L, epsilon, c, tm, tp, mm):
            return 'sliding'
    return 'none'


# ----------------------------------------------------------------------------------------
# predict()
# ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Prediction:
    """
    The paper's per-cycle displacement of x1 for a stroke and a law, where it has one.

    displacement: [m] per period, None when the paper has no closed form.
    regime: 'stick-slip' | 'sliding' | 'none'.
    equation: '(3.15)', '(4.22*)', 'Table 1 integrated', ... or 'none'.
    admissible: the closed form's assumptions hold (Table 2 for square waves).
    note: how it was obtained, in words.
    """

    displacement: Optional[float]
    regime: str
    equation: str
    admissible: bool
    note: str = ''


_NONE = 'none'


def _none(note: str) -> Prediction:
    return Prediction(None, _NONE, _NONE, False, note)


def _mirror(prediction: Prediction, why: str) -> Prediction:
    """Map the mirrored problem's prediction back to x: a cycle's displacement flips."""
    value = prediction.displacement
    return Prediction(None if value is None else -value, prediction.regime,
                      prediction.equation, prediction.admissible,
                      f'{prediction.note}; {why}')


def _one_parameter(delta: float, period: float, friction: Friction, what: str) -> Prediction:
    if friction.is_dry:
        return Prediction(eq_3_15(delta, friction.alpha), 'sliding', '(3.15)', True,
                          f'{what}, dry friction')
    if friction.is_newtonian:
        return Prediction(eq_3_17(delta, friction.beta), 'sliding', '(3.17)', True,
                          f'{what}, Newtonian friction')
    return Prediction(breathing_displacement(delta, period, friction), 'sliding',
                      'Table 1 integrated', True,
                      f'{what}, Bingham friction: Table 1 integrated over the sin^2 stroke')


def _composite(stroke: Polygon, friction: Friction) -> Prediction:
    delta, lam, h = (float(stroke.params[k]) for k in ('delta', 'lambda', 'h'))
    what = 'composite stride (3.25)'
    if friction.is_dry:
        return Prediction(eq_3_26(delta, lam, h, friction.alpha), 'sliding', '(3.26)', True,
                          f'{what}, dry friction')
    if friction.is_newtonian:
        return Prediction(eq_3_29(delta, lam, h, friction.beta), 'sliding', '(3.29)', True,
                          f'{what}, Newtonian friction')
    durations = np.diff(np.append(stroke.kinks(), stroke.period))
    legs = composite_stride_legs(delta, lam, h, durations, friction)
    return Prediction(float(sum(legs)), 'sliding', 'Table 1 integrated', True,
                      f'{what}, Bingham friction: Table 1 at each leg rate times its duration')


def _is_composite(stroke: Polygon) -> bool:
    try:
        delta, lam, h = (float(stroke.params[k]) for k in ('delta', 'lambda', 'h'))
    except (KeyError, TypeError, ValueError):
        return False
    expected = ((lam + delta, lam), (lam, lam + delta), (h * lam, h * (lam + delta)),
                (h * (lam + delta), h * lam))
    return np.allclose(np.asarray(stroke.vertices), expected, rtol=1e-12, atol=0.0)


def _square_wave(stroke: SquareWave, friction: Friction) -> Prediction:
    L, eps, delta, c = stroke.length, stroke.epsilon, stroke.width, stroke.speed  # noqa: N806
    tm, tp, mm, mp = _law(friction)
    regime = table2_regime(eps, delta, L, c, friction)
    kind = 'extension' if eps > 0.0 else 'contraction'
    where = (f'square {kind} wave, continuum (N -> infinity) value'
             + (f'; N = {stroke.n_segments} segments converge to it'
                if stroke.n_segments > 1 else '; N = 1 is a breather, not this'))
    if regime == 'stick-slip':
        bound = eq_4_9(L, eps, c, tm, tp, mm) if eps > 0.0 else eq_4_10(L, eps, c, tm, tp, mp)
        return Prediction(eq_4_7(delta, eps), regime, '(4.7)', True,
                          f'{where}; stick-slip, delta <= delta_max = {bound!r} '
                          f'({"4.9" if eps > 0.0 else "4.10"})')
    if regime == 'sliding':
        law = (tm, tp, mm, mp) if eps > 0.0 else contraction_swap(tm, tp, mm, mp)
        k = (1.0 + eps) * law[2] - law[3]
        if friction.is_newtonian:
            equation = '(4.24)'
        elif k == 0.0:
            equation = '(4.22*)'
        else:
            equation = '(4.22)'
        swap = '' if eps > 0.0 else ', full swap (tau_-, mu_-) <-> (-tau_+, mu_+)'
        return Prediction(sliding_displacement(delta, L, eps, c, friction), regime, equation,
                          True, f'{where}; sliding{swap}, stable form')
    return _none(f'{where}; neither stick-slip nor sliding is admissible (Table 2): a mixed '
                 'motion with no closed form in the paper')


def predict(stroke: Stroke, friction: Friction) -> Prediction:
    """
    Predict the paper's displacement [m] of x1 in one period of `stroke` on `friction`.

    Breathing (any N, the body is one breather): (3.15) dry, (3.17) Newtonian, else Table 1
    integrated. Constant length: the same on the first segment (sec. 3.2). Composite
    stride: (3.26), (3.29), else Table 1 per leg. Square wave: Table 2 decides between
    (4.7) and (4.22)/(4.22*)/(4.24) (continuum value for any N). Other strokes: none.
    Breathers on a law violating (3.13) go through the mirrored problem (x -> -x swaps
    minus and plus and reverses the segments; a cycle's displacement changes sign).
    """
    if isinstance(stroke, Breathing):
        if not friction.is_oriented():
            return _mirror(predict(stroke, friction.mirrored()),
                           'law not oriented (3.13): mirrored problem, sign flipped')
        what = (f'breather of {stroke.n_segments} segments scaling together (3.2)'
                if stroke.n_segments > 1 else 'breather')
        return _one_parameter(stroke.delta, stroke.period, friction, what)
    if isinstance(stroke, ConstantLength):
        if not friction.is_oriented():
            mirrored = ConstantLength(stroke.length, -stroke.delta, stroke.period,
                                      1.0 - stroke.first_fraction)
            return _mirror(predict(mirrored, friction.mirrored()),
                           'law not oriented (3.13): mirrored problem, sign flipped')
        return _one_parameter(stroke.delta, stroke.period, friction,
                              'constant-length crawler: its first segment is a breather (3.24)')
    if isinstance(stroke, Polygon):
        if stroke.kind == 'composite_stride' and _is_composite(stroke):
            return _composite(stroke, friction)
        return _none('general polygon: no closed form in the paper')
    if isinstance(stroke, SquareWave):
        return _square_wave(stroke, friction)
    return _none(f'{stroke.kind}: no closed form in the paper')
