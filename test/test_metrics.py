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

"""core.metrics against energies and forces derived by hand from (2.1), (3.4) and Table 1."""

import math

from crawler_ros.core import theory
from crawler_ros.core.friction import Friction
from crawler_ros.core.metrics import evaluate
from crawler_ros.core.strokes import Breathing, Polygon, SquareWave
import numpy as np
import pytest

# The breathers below have a power that is a polynomial of degree <= 1 in time on every
# setpoint interval, which 4 Gauss nodes integrate to rounding: 1e-12 is the claim.
EXACT = 1e-12


def breather_power_per_length(rate: float, friction: Friction) -> float:
    """
    Return the power per current length [W/m] of a breather at length rate `rate`.

    The rest point splits the body at the fraction c = s_bar / l = -x1dot / ldot (3.4),
    x1dot from Table 1 (theory.table1_velocity, the closed form, not the kernel). On each
    side the velocity runs linearly from 0, so the mean of tau |v| + mu v^2 is
    tau V / 2 + mu V^2 / 3 over a side whose far end moves at V.
    """
    tm, tp, mm, mp = friction.law
    x1dot = theory.table1_velocity(rate, friction)
    speed = abs(rate)
    if rate > 0.0:   # left of s_bar slides back (v < 0), right of it forward
        left, right = -x1dot / rate, 1.0 + x1dot / rate
        return (left * (tm * left * speed / 2 + mm * (left * speed) ** 2 / 3)
                + right * (tp * right * speed / 2 + mp * (right * speed) ** 2 / 3))
    left, right = x1dot / speed, 1.0 - x1dot / speed
    return (left * (tp * left * speed / 2 + mp * (left * speed) ** 2 / 3)
            + right * (tm * right * speed / 2 + mm * (right * speed) ** 2 / 3))


def test_dry_breather_dissipation_and_peak_force():
    # power r l tau_- tau_+ / (2 (tau_- + tau_+)) on both half-strokes: integrated over l
    # from L to L + delta and back, tau_- tau_+ / (tau_- + tau_+) ((L + delta)^2 - L^2) / 2
    length, delta, tm, tp = 1.0, 0.1, 3.0, 1.0
    stroke = Breathing(length, delta, 1.0)
    metrics = evaluate([stroke], Friction(tm, tp), 200.0)
    harmonic = tm * tp / (tm + tp)
    expected = harmonic * ((length + delta) ** 2 - length ** 2) / 2.0
    assert metrics.dissipation[0] == pytest.approx(expected, rel=EXACT, abs=0.0)
    # N is largest at s_bar: tau_- s_bar = tau_- (1 - alpha) l, at l = L + delta
    assert metrics.peak_force[0] == pytest.approx(harmonic * (length + delta), rel=EXACT, abs=0.0)
    alpha = tm / (tm + tp)
    assert metrics.displacement[0] == pytest.approx((2 * alpha - 1) * delta, rel=EXACT, abs=0.0)
    assert metrics.efficiency[0] == pytest.approx((2 * alpha - 1) * delta / expected,
                                                  rel=EXACT, abs=0.0)
    assert metrics.stick_fraction[0] == 0.0   # only the point s_bar is at rest
    assert metrics.travel[0] == pytest.approx(2 * delta, rel=EXACT, abs=0.0)
    assert metrics.speed[0] == pytest.approx(metrics.displacement[0] / stroke.period,
                                             rel=EXACT, abs=0.0)


def test_dry_dissipation_is_rate_independent():
    slow, fast = Breathing(1.0, 0.2, 4.0), Breathing(1.0, 0.2, 0.25)
    metrics = evaluate([slow, fast], Friction(2.0, 1.0), 400.0)
    assert metrics.dissipation[0] == pytest.approx(metrics.dissipation[1], rel=EXACT, abs=0.0)


@pytest.mark.parametrize('law', [(0.0, 0.0, 4.0, 1.0), (0.0, 0.0, 1.0, 3.0),
                                 (2.0, 1.0, 3.0, 0.5), (0.5, 2.0, 0.2, 1.0)])
@pytest.mark.parametrize('delta', [0.15, -0.1])
def test_constant_rate_breather_dissipation(law, delta):
    # one segment from L to L + delta and back at constant rates: the power per length is
    # a function of the rate alone (Table 1), so E = P(r) int l dt on each half
    friction = Friction(*law)
    length, period = 1.0, 2.0
    stroke = Polygon(((length,), (length + delta,)), period)
    metrics = evaluate([stroke], friction, 50.0)
    rate = 2.0 * delta / period
    mean_length = length + delta / 2.0
    expected = (breather_power_per_length(rate, friction)
                + breather_power_per_length(-rate, friction)) * mean_length * period / 2
    assert metrics.dissipation[0] == pytest.approx(expected, rel=EXACT, abs=0.0)
    displacement = (theory.table1_velocity(rate, friction)
                    + theory.table1_velocity(-rate, friction)) * period / 2
    assert metrics.displacement[0] == pytest.approx(displacement, rel=EXACT, abs=0.0)


def test_newtonian_dissipation_closed_form():
    # (3.16) with mu_- = beta^2 mu_+: power mu_+ beta^2 l r^2 / (3 (beta + 1)^2), by hand
    mm, mp, length, delta, period = 4.0, 1.0, 1.0, 0.2, 1.0
    beta = math.sqrt(mm / mp)
    rate = 2 * delta / period
    expected = mp * beta ** 2 * rate ** 2 / (3 * (beta + 1) ** 2) * (length + delta / 2) * period
    stroke = Polygon(((length,), (length + delta,)), period)
    metrics = evaluate([stroke], Friction(0.0, 0.0, mm, mp), 100.0)
    assert metrics.dissipation[0] == pytest.approx(expected, rel=EXACT, abs=0.0)


def test_energy_equals_the_actuators_work_on_a_long_body():
    # virtual work: int -f v ds = -int N dv/ds ds (N = 0 at both ends), with dv/ds =
    # ldot_i / l_i on segment i: an independent sum, from the forces, of the same power
    rng = np.random.default_rng(3)
    vertices = 0.2 + rng.random((5, 6)) * 0.3
    stroke = Polygon(tuple(map(tuple, vertices)), 1.0)
    friction = Friction(1.0, 0.4, 2.0, 0.5)
    from crawler_ros.core import metrics as module
    from crawler_ros.core.batch import velocities
    from crawler_ros.core.schedule import Schedule
    start, end, durations = Schedule.of(stroke, 20.0).intervals
    x, w = np.polynomial.legendre.leggauss(4)
    work = 0.0
    for k in range(len(durations)):
        rates = (end[k] - start[k]) / durations[k]
        for node, weight in zip(0.5 * (x + 1.0), 0.5 * w):
            lengths = start[k] + node * (end[k] - start[k])
            u = velocities(lengths[None], rates[None], friction)
            work += weight * durations[k] * _actuator_power(lengths, rates, float(u[0]),
                                                            friction)
    metrics = module.evaluate([stroke], friction, 20.0)
    assert metrics.dissipation[0] == pytest.approx(work, rel=1e-11, abs=0.0)  # both exact sums
    assert metrics.dissipation[0] > 0.0


def _actuator_power(lengths, rates, u, friction, pieces=8):
    """
    Return -sum_i (ldot_i / l_i) int N ds over the body.

    Each segment is cut at its rest point (v = 0), where f jumps: on each part f is linear
    in s, so the trapezoid gives N exactly at the nodes and Simpson's rule integrates the
    quadratic N exactly.
    """
    total, tension, offset = 0.0, 0.0, u
    for l_i, r_i in zip(lengths, rates):
        cuts = [0.0, l_i]
        if r_i != 0.0 and 0.0 < -offset * l_i / r_i < l_i:
            cuts.insert(1, -offset * l_i / r_i)
        integral = 0.0
        for low, high in zip(cuts[:-1], cuts[1:]):
            s = np.linspace(low, high, 2 * pieces + 1)
            v = offset + r_i * s / l_i
            # the branch of (2.1) of the part's middle (v at a cut is 0 up to rounding)
            negative = offset + r_i * 0.5 * (low + high) / l_i < 0.0
            tm, tp, mm, mp = friction.law
            f = tm - mm * v if negative else -tp - mp * v
            inner = tension - np.concatenate(
                [[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(s))])
            h = s[1] - s[0]
            integral += h / 3 * (inner[0] + inner[-1] + 4 * inner[1:-1:2].sum()
                                 + 2 * inner[2:-1:2].sum())
            tension = inner[-1]
        total -= r_i / l_i * integral
        offset += r_i
    return total


def test_stick_slip_square_wave_sticks_where_the_wave_is_not():
    # dry stick-slip (4.6): everything outside the wave is at rest. Continuum fraction at
    # time t, stage a: (L - c t) / (L + eps c t); b: (L - delta) / (L + eps delta);
    # c: (c t - delta) / (L + eps (L + delta - c t)). N = 40 segments converge to it.
    length, eps, width, speed = 1.0, 0.2, 0.15, 1.0
    friction = Friction(3.0, 1.0)
    assert theory.table2_regime(eps, width, length, speed, friction) == 'stick-slip'
    stroke = SquareWave(length, eps, width, speed, 40)
    metrics = evaluate([stroke], friction, 4000.0)
    t = np.linspace(0.0, stroke.period, 200001)
    ct = speed * t
    fraction = np.where(ct < width, (length - ct) / (length + eps * ct),
                        np.where(ct < length, (length - width) / (length + eps * width),
                                 (ct - width) / (length + eps * (length + width - ct))))
    continuum = float(np.trapezoid(fraction, t)) / stroke.period
    # segments partly covered by a wave edge deform and do not stick: O(1/N) below it
    assert continuum - 2.0 / 40 < metrics.stick_fraction[0] <= continuum + 1e-6
    # (4.7): exact where the N-segment ansatz balances, as here (measured 5e-14)
    assert metrics.displacement[0] == pytest.approx(-eps * width, rel=EXACT, abs=0.0)


def test_no_nan_and_shapes_for_a_mixed_batch():
    strokes = [Breathing(1.0, 0.1, 1.0, 3), Polygon(((0.5, 0.5), (0.6, 0.4)), 1.0),
               SquareWave(1.0, -0.3, 0.2, 0.5, 5)]
    laws = np.array([[1.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 1.0], [2.0, 0.5, 1.0, 0.1]])
    metrics = evaluate(strokes, laws, 100.0)
    for name in ('displacement', 'period', 'speed', 'dissipation', 'efficiency', 'travel',
                 'stick_fraction', 'peak_force'):
        values = getattr(metrics, name)
        assert values.shape == (3,)
        assert np.all(np.isfinite(values)), name
    # a symmetric law moves a breather nowhere, and costs energy all the same
    assert metrics.displacement[0] == pytest.approx(0.0, abs=1e-15)
    assert metrics.dissipation[0] > 0.0
    assert np.all(metrics.stick_fraction >= 0.0) and np.all(metrics.stick_fraction <= 1.0)
