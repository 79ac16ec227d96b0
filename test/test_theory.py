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
Every closed form of the paper against the exact simulator, over parameter ranges.

Exact results (breathers and constant-length crawlers on dry or Newtonian laws, Table 1
over the schedule's piecewise-linear history for any law, composite strides, stick-slip
square waves on N segments where the N-segment ansatz balances) are checked to 1e-12
relative, the bound docs/interfaces.md states ("Time and exactness"). The schedule stamps
setpoints in whole nanoseconds, so where the law is rate dependent (Bingham) the exact
oracle is Table 1 over the schedule's own durations, and the continuous-time closed form
is met to the bound that the rounding of the stamps allows. Sliding square waves are the
continuum limit of N segments: the error is measured at N = 25..200, its order fitted
(~1), and the closed form compared with the Richardson extrapolation of N = 100, 200.
Every number docs/paper-notes.md quotes is asserted here, by the test it names
(assert_quoted: to the last digit printed).
"""

import math

from crawler_ros.core import theory as th
from crawler_ros.core.balance import force_bounds, solve_velocity
from crawler_ros.core.friction import Friction
from crawler_ros.core.schedule import cycle_displacements, sampled_run, Schedule
from crawler_ros.core.strokes import (Breathing, composite_stride, ConstantLength,
                                      PeristalticWave, Polygon, SquareWave)
from hypothesis import given, HealthCheck, settings, strategies as st
import numpy as np
from oracles import assert_mirrored, table1_over_schedule
import pytest

# docs/interfaces.md: the integration is exact to 1e-12 relative (closed form, or Gauss-Legendre
# to 1e-14; docs/paper/README.md measures at most 5.2e-14). A core off by 1e-11 fails it.
EXACT = 1e-12
L = 1.0

# Laws of every kind: dry, Newtonian, Bingham; oriented or not (3.13); one side free.
LAWS = [
    Friction(1.0, 0.4), Friction(0.3, 1.0), Friction(1.0, 1.0), Friction(1.0, 0.0),
    Friction(0.0, 0.0, 4.0, 1.0), Friction(0.0, 0.0, 0.5, 2.0), Friction(0.0, 0.0, 1.0, 1.0),
    Friction(0.0, 0.0, 3.0, 0.0), Friction(0.0, 0.0, 0.0, 3.0),
    Friction(1.0, 0.5, 2.0, 4.0), Friction(0.2, 1.0, 0.1, 3.0), Friction(0.3, 0.5, 4.0, 1.0),
    Friction(1.0, 0.3, 2.0, 0.5), Friction(0.7, 0.7, 1.0, 1.0), Friction(0.5, 0.0, 0.0, 2.0),
]
BINGHAM = [f for f in LAWS if not f.is_dry and not f.is_newtonian]


def law_id(f: Friction) -> str:
    return f'{f.tau_minus:g}-{f.tau_plus:g}-{f.mu_minus:g}-{f.mu_plus:g}'


def simulate(stroke, friction, rate=10.0) -> float:
    return float(cycle_displacements(Schedule.of(stroke, rate), friction, 1)[0])


def assert_close(got, want, scale, rel=EXACT, what=''):
    assert abs(got - want) <= rel * max(abs(want), scale), \
        f'{what}: got {got!r}, want {want!r}, diff {got - want!r}'


def assert_quoted(got, text, what=''):
    """Assert that got, rounded to the last digit of text, is text (docs/paper-notes.md)."""
    mantissa, _, exponent = text.lower().partition('e')
    decimals = len(mantissa.split('.')[1]) if '.' in mantissa else 0
    half_digit = 0.5 * 10.0 ** (int(exponent or 0) - decimals)
    assert abs(got - float(text)) <= half_digit * (1.0 + 1e-9), f'{what}: {got!r} is not {text}'


def table1_over_samples(stroke, friction, rate, segment=None) -> float:
    """Table 1 over the piecewise-linear history through the sample times (continuous time)."""
    times = stroke.sample_times(rate)
    lengths = stroke.lengths(times)
    total = lengths.sum(axis=1) if segment is None else lengths[:, segment]
    dt = np.diff(times)
    return float(np.sum(th.table1_velocity(np.diff(total) / dt, friction) * dt))


# ----------------------------------------------------------------------------------------
# Table 1 and (3.5)-(3.16)
# ----------------------------------------------------------------------------------------

RATES = np.concatenate([-np.logspace(-4, 3, 15), [0.0], np.logspace(-4, 3, 15)])


@pytest.mark.parametrize('friction', LAWS, ids=law_id)
@pytest.mark.parametrize('n', [1, 4])
def test_table1_is_the_balance(friction, n):
    for ldot in RATES:
        got = solve_velocity(np.full(n, 0.7 / n), np.full(n, ldot / n), friction)
        assert_close(th.table1_velocity(ldot, friction), got, abs(ldot), what=f'ldot={ldot}')


@pytest.mark.parametrize('friction', [f for f in LAWS if f.mu_minus != f.mu_plus
                                      or f.tau_minus + f.tau_plus > 0], ids=law_id)
def test_table1_printed_and_the_root_of_3_10(friction):
    # both columns as printed, for mu_- < mu_+ and tau_- < tau_+ too: always the root x1dot^-
    # On 1e-2 < |ldot| < 1e2 the printed forms keep their digits (they agree to 1.7e-15
    # there, docs/paper/README.md; they cancel outside): exact to EXACT. The residual of
    # (3.7) and the ends of (3.11), (3.12) are rounding: 1e-12 of the terms' size.
    for ldot in RATES[(np.abs(RATES) > 1e-2) & (np.abs(RATES) < 1e2)]:
        stable = th.table1_velocity(ldot, friction)
        assert_close(th.table1_printed(ldot, friction), stable, abs(ldot))
        tau_1, mu_1, tau_2, mu_2 = th.eq_3_5(ldot, friction)
        assert abs(th.eq_3_7(stable, ldot, tau_1, mu_1, tau_2, mu_2)) <= EXACT * (
            abs(tau_1) + abs(tau_2) + (mu_1 + mu_2) * abs(ldot))
        ratio = stable / ldot                               # (3.11): C in [-1, 0]
        assert -1.0 - 1e-12 <= ratio <= 1e-12
        if mu_1 != mu_2:
            assert_close(th.eq_3_10(ldot, tau_1, tau_2, mu_1, mu_2), stable, abs(ldot))
            other = th.eq_3_10(ldot, tau_1, tau_2, mu_1, mu_2, sign=+1) / ldot
            assert not -1.0 < other < 0.0                   # the other root is never admissible
            low, high = th.eq_3_12(ldot, tau_1, tau_2, mu_1, mu_2)
            disc = th.eq_3_9(ldot, tau_1, tau_2, mu_1, mu_2)
            assert low * (1 - 1e-12) <= disc <= high * (1 + 1e-12)
        else:
            assert_close(th.eq_3_8(ldot, tau_1, tau_2, mu_1), stable, abs(ldot))


def test_eq_3_12_needs_ldot_not_l():
    # (3.12) printed with (tau_1 - tau_2)/l: false at l = 1, ldot = 0.1 (docs/paper-notes.md)
    friction, length, ldot = Friction(1.0, 0.5, 2.0, 1.0), 1.0, 0.1
    tau_1, mu_1, tau_2, mu_2 = th.eq_3_5(ldot, friction)
    disc = th.eq_3_9(ldot, tau_1, tau_2, mu_1, mu_2)
    printed = [(f(mu_1, mu_2) + (tau_1 - tau_2) / length) ** 2 for f in (min, max)]
    assert disc > printed[1]            # 267 > 12.25: the printed upper bound fails
    low, high = th.eq_3_12(ldot, tau_1, tau_2, mu_1, mu_2)
    assert low < disc < high            # 256 < 267 < 289
    for got, text in zip([disc, *printed, low, high], ['267', '6.25', '12.25', '256', '289']):
        assert_quoted(got, text)


def test_eq_3_9_can_vanish():
    # 'at least one of [the first two terms of (3.9)] is positive' fails for a Newtonian
    # law with one mu = 0: Delta = 0, a double root, still the right one
    for friction in (Friction(0.0, 0.0, 3.0, 0.0), Friction(0.0, 0.0, 0.0, 3.0)):
        for ldot in (-0.5, 0.5):
            tau_1, mu_1, tau_2, mu_2 = th.eq_3_5(ldot, friction)
            assert th.eq_3_9(ldot, tau_1, tau_2, mu_1, mu_2) == 0.0
            assert_close(th.eq_3_10(ldot, tau_1, tau_2, mu_1, mu_2),
                         solve_velocity([1.0], [ldot], friction), abs(ldot))


def test_table1_printed_cancels_near_equal_mu():
    # the printed right column loses digits as mu_- -> mu_+; the stable form does not
    ldot = 0.01
    friction = Friction(1.0, 0.5, 1.0 + 1e-9, 1.0)
    exact = solve_velocity([1.0], [ldot], friction)
    assert_quoted(exact, '-0.00334437086092345')
    assert_close(th.table1_velocity(ldot, friction), exact, ldot)
    # what the printed form returns is rounding noise (3.4e-6 off here); it is far off
    assert abs(th.table1_printed(ldot, friction) - exact) > 1e-6 * abs(exact)


@pytest.mark.parametrize('tau_plus', [0.0, 0.2, 0.5, 1.0, 3.0])
def test_eq_3_14_dry(tau_plus):
    friction = Friction(1.0, tau_plus)
    for ldot in RATES:
        assert_close(th.eq_3_14(ldot, friction.alpha), th.table1_velocity(ldot, friction),
                     abs(ldot))


@pytest.mark.parametrize('mus', [(4.0, 1.0), (1.0, 4.0), (1.0, 1.0), (2.0, 0.0), (0.0, 2.0)])
def test_eq_3_16_newtonian(mus):
    friction = Friction(0.0, 0.0, *mus)
    for ldot in RATES:
        assert_close(th.eq_3_16(ldot, friction.beta), th.table1_velocity(ldot, friction),
                     abs(ldot))


def test_table1_scale_invariant_and_independent_of_l():
    for friction in LAWS:
        for ldot in (-3.0, -0.01, 0.2, 7.0):
            value = th.table1_velocity(ldot, friction)
            assert_close(th.table1_velocity(ldot, friction.scaled(17.0)), value, abs(ldot))
            for length in (0.01, 1.0, 50.0):
                assert_close(solve_velocity([length], [ldot], friction), value, abs(ldot))


# ----------------------------------------------------------------------------------------
# Breathers (3.15), (3.17), Table 1 integrated; constant length (sec. 3.2)
# ----------------------------------------------------------------------------------------

DELTAS = [0.3, -0.3, 0.05, -0.6, 2.0]


@pytest.mark.parametrize('tau_plus', [0.0, 0.25, 0.5, 1.0, 2.0])
@pytest.mark.parametrize('delta', DELTAS)
@pytest.mark.parametrize('n, rate', [(1, 1.0), (3, 7.3), (10, 2.0)])
def test_breathing_dry_eq_3_15(tau_plus, delta, n, rate):
    friction = Friction(1.0, tau_plus)
    stroke = Breathing(L, delta, 2.0, n)
    want = th.eq_3_15(delta, friction.alpha)
    assert_close(simulate(stroke, friction, rate), want, abs(delta))
    assert_close(th.predict(stroke, friction).displacement, want, abs(delta))


@pytest.mark.parametrize('mu_plus', [0.0, 0.25, 1.0, 4.0, 16.0])
@pytest.mark.parametrize('delta', DELTAS)
@pytest.mark.parametrize('n, rate', [(1, 1.0), (3, 7.3), (10, 2.0)])
def test_breathing_newtonian_eq_3_17(mu_plus, delta, n, rate):
    friction = Friction(0.0, 0.0, 4.0, mu_plus)
    stroke = Breathing(L, delta, 0.5, n)
    want = th.eq_3_17(delta, friction.beta)
    assert_close(simulate(stroke, friction, rate), want, abs(delta))
    assert_close(th.predict(stroke, friction).displacement, want, abs(delta))


@pytest.mark.parametrize('beta2, quoted', [(1e2, '0.245455'), (1e4, '0.294059'),
                                           (1e6, '0.299401')])
def test_newtonian_breather_tends_to_delta_as_mu_ratio_grows(beta2, quoted):
    # after (3.17): it is mu_-/mu_+ -> infinity (not tau_-/tau_+) that gives delta
    friction, delta = Friction(0.0, 0.0, beta2, 1.0), 0.3
    for n, rate in ((1, 1.0), (3, 7.3)):
        got = simulate(Breathing(L, delta, 0.5, n), friction, rate)
        assert_close(got, th.eq_3_17(delta, friction.beta), delta)
        assert_quoted(got, quoted)


@pytest.mark.parametrize('friction', BINGHAM, ids=law_id)
@pytest.mark.parametrize('delta, period', [(0.3, 2.0), (-0.3, 0.1), (0.05, 50.0)])
def test_breathing_bingham_table1(friction, delta, period):
    stroke = Breathing(L, delta, period, 2)
    # exact: Table 1 over the schedule's history is what the simulator integrates
    for rate in (5.0 / period, 37.0 / period):
        assert_close(simulate(stroke, friction, rate),
                     table1_over_schedule(stroke, friction, rate), abs(delta))
    # the sin^2 stroke: the piecewise-linear history (in continuous time) converges at
    # second order in the step (the kinks t = 0, T/2 are samples) to the quadrature of
    # predict; Richardson of two halvings removes the step^2 term, leaving O(step^4) and
    # the rounding of 4e4 terms (1e-11 |delta| bounds both). Table 1 is vectorised.
    want = th.predict(stroke, friction)
    assert want.equation == 'Table 1 integrated'
    errors = [table1_over_samples(stroke, friction, n / period) - want.displacement
              for n in (20000, 40000)]
    assert abs(4.0 * errors[1] - errors[0]) / 3.0 <= 1e-11 * abs(delta)
    if abs(errors[1]) > 1e-12 * abs(delta):          # the ratio of halvings: 4, order 2
        assert 3.9 < errors[0] / errors[1] < 4.1


def test_predict_of_a_bingham_breather_is_the_sin2_stroke():
    # docs/paper-notes.md 5: predict integrates the sin^2 stroke; 10 setpoints/s differ 1 %
    friction, stroke = Friction(1.0, 0.5, 2.0, 4.0), Breathing(L, 0.3, 2.0)
    simulated = simulate(stroke, friction, 10.0)
    assert_close(simulated, table1_over_schedule(stroke, friction, 10.0), 0.3)
    assert_quoted(simulated, '0.037809')
    assert_quoted(th.predict(stroke, friction).displacement, '0.037419')


def test_breathing_quadrature_reduces_to_3_15_and_3_17():
    for delta in (0.3, -0.2):
        for friction in (Friction(1.0, 0.3), Friction(0.0, 0.0, 4.0, 1.0)):
            want = (th.eq_3_15(delta, friction.alpha) if friction.is_dry
                    else th.eq_3_17(delta, friction.beta))
            assert_close(th.breathing_displacement(delta, 1.3, friction), want, abs(delta))


def test_bingham_orientation_by_mu_can_move_backwards():
    # (3.13) orients by mu when mu_- != mu_+; a Bingham breather then need not move forward
    # (sec. 3.3 says both section-3 strokes 'produce a positive displacement')
    friction = Friction(0.3, 0.5, 4.0, 1.0)
    assert friction.is_oriented()
    slow, fast = Breathing(L, 0.3, 100.0), Breathing(L, 0.3, 0.01)
    assert simulate(slow, friction, 1.0) < 0.0 < simulate(fast, friction, 1000.0)
    assert_quoted(simulate(slow, friction, 1.0), '-0.071164')
    for period, quoted in ((100.0, '-0.071163'), (1.0, '0.038495'), (0.01, '0.098856')):
        assert_quoted(th.predict(Breathing(L, 0.3, period), friction).displacement, quoted)


@pytest.mark.parametrize('friction', [Friction(1.0, 0.3), Friction(0.0, 0.0, 4.0, 1.0)],
                         ids=law_id)
@pytest.mark.parametrize('delta, fraction', [(0.3, 0.5), (-0.2, 0.4), (0.55, 0.3),
                                             (-0.05, 0.8)])
def test_constant_length_exact(friction, delta, fraction):
    stroke = ConstantLength(L, delta, 1.0, fraction)
    want = th.predict(stroke, friction)
    assert want.equation == ('(3.15)' if friction.is_dry else '(3.17)')
    assert_close(simulate(stroke, friction, 3.0), want.displacement, abs(delta))


@pytest.mark.parametrize('friction', BINGHAM[:4], ids=law_id)
def test_constant_length_bingham_is_its_first_segment(friction):
    stroke = ConstantLength(L, -0.3, 0.7, 0.6)
    for rate in (4.0, 30.0):
        assert_close(simulate(stroke, friction, rate),
                     table1_over_schedule(stroke, friction, rate, segment=0), 0.3)
    # the same quadrature of the same first segment: equal but for rounding
    assert_close(th.predict(stroke, friction).displacement,
                 th.predict(Breathing(0.6, -0.3, 0.7), friction).displacement, 0.3, 1e-14)


@pytest.mark.parametrize('friction', LAWS, ids=law_id)
def test_predict_equals_the_mirrored_problem(friction):
    # x -> -x: minus and plus swap, segments reverse, a cycle's displacement flips sign
    for stroke, mirror in ((Breathing(L, 0.3, 2.0, 3), Breathing(L, 0.3, 2.0, 3)),
                           (ConstantLength(L, 0.2, 1.0, 0.3),
                            ConstantLength(L, -0.2, 1.0, 0.7))):
        direct = th.predict(stroke, friction).displacement
        mirrored = th.predict(mirror, friction.mirrored()).displacement
        assert_close(direct, -mirrored, 0.3)
        if friction.is_dry or friction.is_newtonian:
            assert_close(simulate(stroke, friction, 3.0), direct, 0.3)
            assert_close(simulate(mirror, friction.mirrored(), 3.0), mirrored, 0.3)


# ----------------------------------------------------------------------------------------
# Composite stride (3.25)-(3.30)
# ----------------------------------------------------------------------------------------

STRIDES = [(0.2, 0.3, 2.0), (0.5, 0.01, 20.0), (0.1, 1.0, 1.2), (1.0, 0.05, 5.0),
           (0.3, 0.3, 1.01)]


def leg_displacements(stroke, friction):
    times, _, x = sampled_run(stroke, friction, 1e-9)   # one step: the samples are the vertices
    assert len(times) == 5
    return np.diff(x)


@pytest.mark.parametrize('delta, lam, h', STRIDES)
@pytest.mark.parametrize('alpha', [0.5, 0.55, 0.6, 2.0 / 3.0, 0.8, 1.0])
def test_composite_stride_dry(delta, lam, h, alpha):
    friction = Friction(alpha, 1.0 - alpha)
    stroke = composite_stride(delta, lam, h, 3.0)
    scale = delta + lam * h
    legs = leg_displacements(stroke, friction)
    for got, want in zip(legs, th.eq_3_25(delta, lam, h, alpha)):
        assert_close(got, want, scale)
    net = th.eq_3_26(delta, lam, h, alpha)
    assert_close(float(np.sum(legs)), net, scale)
    assert_close(th.predict(stroke, friction).displacement, net, scale)
    negative, threshold = th.eq_3_27(delta, lam, h, alpha)
    assert threshold < 1.0 / 3.0
    if abs(2.0 * alpha - 1.0 - threshold) > 1e-12:   # on the boundary the sign is rounding's
        assert negative == (np.sum(legs) < 0.0)


@pytest.mark.parametrize('delta, lam, h', STRIDES)
@pytest.mark.parametrize('beta', [1.0, 1.1, 1.3, 1.6, 2.0, 3.0, math.inf])
def test_composite_stride_newtonian(delta, lam, h, beta):
    friction = Friction(0.0, 0.0, beta ** 2 if math.isfinite(beta) else 1.0,
                        1.0 if math.isfinite(beta) else 0.0)
    stroke = composite_stride(delta, lam, h, 3.0)
    scale = delta + lam * h
    legs = leg_displacements(stroke, friction)
    for got, want in zip(legs, th.eq_3_28(delta, lam, h, friction.beta)):
        assert_close(got, want, scale)
    net = th.eq_3_29(delta, lam, h, friction.beta)
    assert_close(float(np.sum(legs)), net, scale)
    assert_close(th.predict(stroke, friction).displacement, net, scale)
    negative, threshold = th.eq_3_30(delta, lam, h, friction.beta)
    assert threshold < 1.0
    if abs(friction.beta - 1.0 - threshold) > 1e-12:  # on the boundary the sign is rounding's
        assert negative == (np.sum(legs) < 0.0)


def test_composite_stride_signs_cover_both_sides():
    # the grids above hold strides on both sides of (3.27) and (3.30)
    dry = {th.eq_3_27(d, lam, h, a)[0] for d, lam, h in STRIDES for a in (0.5, 0.6, 0.8)}
    newt = {th.eq_3_30(d, lam, h, b)[0] for d, lam, h in STRIDES for b in (1.0, 1.3, 3.0)}
    assert dry == {True, False} and newt == {True, False}
    # the limits h -> inf, lam/delta -> 0: alpha < 2/3 (tau_-/tau_+ < 2), beta < 2
    assert th.eq_3_27(1.0, 1e-9, 1e9, 2.0 / 3.0 - 1e-6)[0]
    assert not th.eq_3_27(1.0, 1e-9, 1e9, 2.0 / 3.0 + 1e-6)[0]
    assert th.eq_3_30(1.0, 1e-9, 1e9, 2.0 - 1e-6)[0]
    assert not th.eq_3_30(1.0, 1e-9, 1e9, 2.0 + 1e-6)[0]


@pytest.mark.parametrize('friction', BINGHAM, ids=law_id)
@pytest.mark.parametrize('delta, lam, h', STRIDES[:3])
@pytest.mark.parametrize('period', [0.05, 3.0, 100.0])
def test_composite_stride_bingham(friction, delta, lam, h, period):
    stroke, rate = composite_stride(delta, lam, h, period), 2.0 / period
    want = th.predict(stroke, friction)
    assert want.equation == 'Table 1 integrated'
    simulated, scale = simulate(stroke, friction, rate), delta + lam * h
    legs = stride_over_schedule(stroke, friction, rate)
    assert_close(simulated, math.fsum(legs), scale)
    # predict runs the legs in continuous time; the schedule's stamps are whole ns, so each
    # interval's duration is off by up to 1 ns, and on a rate-dependent law that moves the
    # cycle by at most what 1 ns more per interval moves it (measured: up to 5.6e-10 rel.)
    longer = stride_over_schedule(stroke, friction, rate, extra=1e-9)
    bound = float(np.sum(np.abs(longer - legs)))
    assert abs(simulated - want.displacement) <= 1.01 * bound + EXACT * scale


def stride_over_schedule(stroke, friction, rate, extra=0.0) -> np.ndarray:
    """
    Return each schedule interval's displacement by Table 1, `extra` [s] added to each duration.

    Sec. 3.3: the stride's legs are breathers (3.2) or constant-length crawlers (3.18),
    whose motion is their first segment's.
    """
    start, end, durations = Schedule.of(stroke, rate).intervals
    legs = []
    for before, after, duration in zip(start, end, durations + extra):
        ratios = after / before
        if np.allclose(ratios, ratios[0], rtol=1e-12, atol=0.0):     # (3.2): a breather
            change = after.sum() - before.sum()
        else:                                                       # (3.18): its first segment
            assert abs(after.sum() - before.sum()) <= 1e-12 * before.sum()
            change = after[0] - before[0]
        legs.append(th.table1_velocity(change / duration, friction) * duration)
    return np.array(legs)


# ----------------------------------------------------------------------------------------
# Stick-slip square waves (4.6)-(4.11)
# ----------------------------------------------------------------------------------------


def stick_slip_balances(stroke, friction) -> bool:
    """
    Whether the ansatz (4.6) satisfies 0 in F on the N-segment body at every setpoint.

    F is linear in time between kinks (fixed rates), so the ends of each interval suffice.
    """
    eps, c, delta = stroke.epsilon, stroke.speed, stroke.width
    times = stroke.sample_times(1e-9)
    scale = stroke.length * (1.0 + abs(eps)) * (
        max(friction.tau_minus, friction.tau_plus)
        + max(friction.mu_minus, friction.mu_plus) * abs(eps) * c)
    for start, stop in zip(times[:-1], times[1:]):
        mid = 0.5 * (start + stop)
        rates, u = stroke.rates(mid), th.eq_4_6(mid, delta, eps, c)
        for t in (start, stop):
            # force_bounds sums N <= 400 terms of size <= scale: rounding is below 1e-13 scale
            low, high = force_bounds(stroke.lengths(t), rates, friction, u)
            if low > 1e-12 * scale or high < -1e-12 * scale:
                return False
    return True


def delta_max(friction, eps, c=1.0):
    if eps > 0.0:
        return th.eq_4_9(L, eps, c, friction.tau_minus, friction.tau_plus, friction.mu_minus)
    return th.eq_4_10(L, eps, c, friction.tau_minus, friction.tau_plus, friction.mu_plus)


STICKY = [(Friction(1.0, 1.0, 0.5, 0.5), 0.5), (Friction(1.0, 1.0, 0.5, 0.5), -0.5),
          (Friction(0.4, 1.0), 0.8), (Friction(1.0, 0.3, 0.2, 0.7), -0.7),
          (Friction(1.0, 0.3), 0.2), (Friction(2.0, 1.0, 1.0, 0.0), -0.95),
          (Friction(0.0, 1.0, 3.0, 0.0), 0.3)]


@pytest.mark.parametrize('n', [1, 7, 1000])
def test_square_wave_lengths_are_the_covered_fraction_of_each_segment(n):
    """Section 4's lengths, l_i = L/N + epsilon |covered part of segment i|, to the bit."""
    eps, delta = -0.3, 0.25
    stroke = SquareWave(L, eps, delta, 1.0, n)
    edges = np.linspace(0.0, L, n + 1)

    def expected(t):
        front = np.asarray(t)[..., None]   # c = 1
        covered = np.clip(np.minimum(edges[1:], front) - np.maximum(edges[:-1], front - delta),
                          0.0, None)
        return (edges[1:] - edges[:-1]) + eps * covered
    times = np.concatenate([np.linspace(0.0, stroke.period, 400, endpoint=False),
                            stroke.kinks()])
    assert np.array_equal(stroke.lengths(times), expected(times))
    assert np.array_equal(stroke.lengths(0.4), expected(0.4))


@pytest.mark.parametrize('friction, eps', STICKY, ids=[f'{law_id(f)}_{e}' for f, e in STICKY])
@pytest.mark.parametrize('fraction', [0.2, 0.6, 0.95])
def test_stick_slip_exact_on_n_segments(friction, eps, fraction):
    delta = fraction * delta_max(friction, eps)
    stroke = SquareWave(L, eps, delta, 1.0, 100)
    prediction = th.predict(stroke, friction)
    assert (prediction.regime, prediction.equation) == ('stick-slip', '(4.7)')
    assert prediction.displacement == th.eq_4_7(delta, eps)
    assert stick_slip_balances(stroke, friction)
    assert_close(simulate(stroke, friction), -eps * delta, delta)


@pytest.mark.parametrize('friction, eps', STICKY[:4],
                         ids=[f'{law_id(f)}_{e}' for f, e in STICKY[:4]])
def test_stick_slip_exact_iff_the_segments_balance(friction, eps):
    # exact for every N where the N-segment ansatz balances; that needs delta below
    # delta_max by O(L/N), so near the boundary only large N stick; N = 1 is a breather
    delta = 0.9 * delta_max(friction, eps)
    for n in (1, 2, 5, 20, 50):
        stroke = SquareWave(L, eps, delta, 1.0, n)
        got = simulate(stroke, friction)
        exact = abs(got + eps * delta) <= EXACT * abs(eps * delta)
        assert exact == stick_slip_balances(stroke, friction), n
    assert stick_slip_balances(SquareWave(L, eps, delta, 1.0, 50), friction)
    assert not stick_slip_balances(SquareWave(L, eps, delta, 1.0, 5), friction)
    # N = 1: a breather at |ldot| = |eps| c while the wave enters and leaves (Table 1;
    # over the schedule, whose stamps round delta/c to whole ns)
    one = SquareWave(L, eps, delta, 1.0, 1)
    assert_close(simulate(one, friction), table1_over_schedule(one, friction, 10.0), delta)
    continuous = delta * (th.table1_velocity(eps, friction) + th.table1_velocity(-eps, friction))
    assert_close(simulate(one, friction), continuous, delta, 1e-9)   # 1 ns in 0.3 s


def test_stick_slip_just_below_delta_max():
    friction, eps = Friction(1.0, 0.3, 0.2, 0.7), -0.7
    delta = 0.995 * delta_max(friction, eps)
    stroke = SquareWave(L, eps, delta, 1.0, 400)
    assert stick_slip_balances(stroke, friction)
    assert_close(simulate(stroke, friction), -eps * delta, delta)
    # docs/paper-notes.md 2.4: law (1, 1, 0.5, 0.5), eps 0.5, closer to delta_max: the
    # N-segment body sticks from N = 200 at 0.98 delta_max and from N = 400 at 0.99
    friction, eps = STICKY[0]
    for fraction, exact_from in ((0.98, 200), (0.99, 400)):
        delta = fraction * delta_max(friction, eps)
        for n in (exact_from // 2, exact_from):
            got = simulate(SquareWave(L, eps, delta, 1.0, n), friction)
            assert (abs(got + eps * delta) <= EXACT * delta) == (n == exact_from), (fraction, n)


def test_stick_slip_on_n_segments_as_the_notes_say():
    # docs/paper-notes.md 2.4: law (1, 1, 0.5, 0.5), eps = 0.5, delta = 0.9 delta_max
    friction, eps = STICKY[0]
    delta = 0.9 * delta_max(friction, eps)
    assert_quoted(delta, '0.31304')
    assert_quoted(-eps * delta, '-0.156522')
    for n, quoted in ((1, '0'), (2, '-0.045848'), (5, '-0.079634'), (10, '-0.113893'),
                      (20, '-0.142621'), (50, '-0.156522'), (100, '-0.156522')):
        got = simulate(SquareWave(L, eps, delta, 1.0, n), friction)
        assert_quoted(got, quoted, f'N = {n}')
        if n >= 50:
            assert_close(got, -eps * delta, delta)


@pytest.mark.parametrize('alpha', [0.25, 0.5, 0.75, 1.0])
@pytest.mark.parametrize('eps', [-0.9, -0.5, -0.1, 0.1, 0.5, 0.9])
def test_eq_4_11_is_the_largest_stick_slip(alpha, eps):
    friction = Friction(alpha, 1.0 - alpha) if alpha < 1.0 else Friction(1.0, 0.0)
    dmax = delta_max(friction, eps)
    assert_close(th.eq_4_11(L, eps, alpha), th.eq_4_7(dmax, eps), L)
    if dmax > 0.0:
        assert th.table2_regime(eps, dmax, L, 1.0, friction) == 'stick-slip'
        assert th.table2_regime(eps, dmax * (1 + 1e-9), L, 1.0, friction) == 'none'
    # Fig. 6: negative for extension, positive for contraction waves; |.| falls (rises)
    # with alpha; -> L as eps -> -1
    value = th.eq_4_11(L, eps, alpha)
    assert (value < 0.0) == (eps > 0.0) or alpha == 1.0 and eps > 0.0
    larger = th.eq_4_11(L, eps, min(alpha + 0.1, 1.0))
    if alpha < 1.0:
        assert (abs(larger) < abs(value)) == (eps > 0.0)
    # (4.11) at eps = -1 + e is L (1 - e) alpha / (alpha + e (1 - alpha)): L - O(e / alpha)
    assert th.eq_4_11(L, -1.0 + 1e-12, alpha) == pytest.approx(L, rel=1e-11, abs=0.0)


@pytest.mark.parametrize('friction, eps', [(Friction(1.0, 1.0), 0.5), (Friction(1.0, 0.6), -0.4),
                                           (Friction(0.7, 1.0), 0.6)], ids=['a', 'b', 'c'])
def test_dry_wave_past_delta_max_jumps(friction, eps):
    # not in the paper: past delta_max a dry wave anchors and the displacement jumps to
    # eps (L - 2 delta_max), whatever delta
    dmax = delta_max(friction, eps)
    want = th.dry_wave_beyond_stick_slip(L, eps, 1.0, friction.tau_minus, friction.tau_plus)
    for fraction in (1.05, 1.3):
        stroke = SquareWave(L, eps, min(fraction * dmax, 0.99), 1.0, 200)
        assert th.predict(stroke, friction).displacement is None
        # first order in L/N (a partly covered segment at each edge of the anchored part)
        assert abs(simulate(stroke, friction) - want) <= 2.0 * abs(eps) * L / 200
    if (friction.law, eps) == ((1.0, 1.0, 0.0, 0.0), 0.5):    # docs/paper-notes.md 2.5
        assert_quoted(dmax, '0.4')
        assert_quoted(want, '0.1')
        assert_close(simulate(SquareWave(L, eps, 0.38, 1.0, 200), friction), -0.19, 0.38)
        for delta in (0.42, 0.52):
            for n, quoted in ((100, '0.099055'), (200, '0.099527')):
                assert_quoted(simulate(SquareWave(L, eps, delta, 1.0, n), friction), quoted)


# ----------------------------------------------------------------------------------------
# Sliding square waves (4.12)-(4.24)
# ----------------------------------------------------------------------------------------


def continuum(friction, eps, delta, c=1.0, ns=(100, 200)):
    """Simulate one cycle at each N in ns (delta N/L integer keeps the error regular)."""
    return np.array([simulate(SquareWave(L, eps, delta, c, n), friction) for n in ns])


def assert_converges(sims, want, eps, ns=(100, 200)):
    """
    Assert the error at the finest N is below 5|eps|L/N, and Richardson's at least 10x less.

    The N-segment error is first order, O(|eps| L/N) (the partly covered segments at the
    wave's edges; docs/paper-notes.md 4 measures up to 3.1 |eps| L/N), so Richardson's
    2 S_2N - S_N removes its leading term (measured 72 to 3900x closer); 1e-6 L is the
    second-order remainder left where the first-order error is itself tiny.
    """
    error = sims[-1] - want
    richardson = 2.0 * sims[-1] - sims[-2] - want
    assert abs(error) <= 5.0 * abs(eps) * L / ns[-1], (sims, want)
    assert abs(richardson) <= 0.1 * abs(error) + 1e-6 * L, (sims, want, richardson)


FIG7_EPS = [-0.9, -0.6, -0.25, 0.2, 0.6, 0.95]


@pytest.mark.parametrize('beta2', [0.25, 0.5, 1.0, 2.0, 4.0])
@pytest.mark.parametrize('eps', FIG7_EPS)
def test_sliding_newtonian_fig7(beta2, eps):
    friction, delta = Friction(0.0, 0.0, beta2, 1.0), 0.25 * L
    stroke = SquareWave(L, eps, delta, 1.0, 200)
    prediction = th.predict(stroke, friction)
    assert (prediction.regime, prediction.equation) == ('sliding', '(4.24)')
    want = th.eq_4_24(delta, L, eps, math.sqrt(beta2))
    assert_close(prediction.displacement, want, delta)
    # the printed form's terms cancel as (1 + eps) b -> 1 (docs/paper-notes.md 1.4): on this
    # grid it keeps 5.9e-13 of delta; the notes' bound away from the special case is 1e-11
    assert_close(th.eq_4_24_printed(delta, L, eps, math.sqrt(beta2)), want, delta, 1e-11)
    assert_converges(continuum(friction, eps, delta), want, eps)


# docs/paper-notes.md 2.2: (4.24)/L at delta/L = 0.25, to the four decimals printed there
FIG7_TABLE_EPS = [-0.999, -0.75, -0.5, -0.25, 0.25, 0.5, 0.75, 0.999]
FIG7_TABLE = {
    0.25: '0.2485 0.0000 -0.0787 -0.0667 -0.0393 -0.0702 -0.0933 -0.1087',
    0.5: '0.2491 0.0815 0.0000 -0.0217 -0.0198 -0.0255 -0.0186 -0.0001',
    1.0: '0.2494 0.1308 0.0544 0.0128 0.0114 0.0433 0.0928 0.1571',
    2.0: '0.2496 0.1581 0.0872 0.0351 0.0541 0.1334 0.2326 0.3473',
    4.0: '0.2497 0.1725 0.1054 0.0481 0.1026 0.2304 0.3765 0.5359',
}


@pytest.mark.parametrize('beta2', sorted(FIG7_TABLE))
def test_fig7_table_of_the_notes(beta2):
    for eps, quoted in zip(FIG7_TABLE_EPS, FIG7_TABLE[beta2].split()):
        assert_quoted(th.eq_4_24(0.25 * L, L, eps, math.sqrt(beta2)) / L, quoted, f'eps {eps}')


SLIDING_BINGHAM = [(Friction(0.5, 0.0, 1.0, 2.0), 0.5, 0.3),
                   (Friction(0.2, 0.0, 0.3, 1.5), 0.9, 0.6),
                   (Friction(1.0, 0.0, 0.0, 1.0), 0.4, 0.2),
                   (Friction(0.5, 0.0, 1.0, 2.0), 0.5, 0.99 * 4.0 / 7.0),     # just below (4.14)
                   (Friction(0.0, 0.8, 2.0, 1.0), -0.4, 0.3),
                   (Friction(0.0, 0.3, 2.0, 3.0), -0.7, 0.7),
                   (Friction(0.0, 1.0, 1.0, 0.0), -0.5, 0.15)]


@pytest.mark.parametrize('friction, eps, delta', SLIDING_BINGHAM,
                         ids=[f'{law_id(f)}_{e}' for f, e, _ in SLIDING_BINGHAM])
def test_sliding_bingham(friction, eps, delta):
    # tau_+ = 0 for extension, tau_- = 0 for contraction waves (Table 2)
    c = 1.0
    assert delta < th.sliding_delta_max(L, eps, c, friction.tau_minus, friction.tau_plus,
                                        friction.mu_minus, friction.mu_plus)
    prediction = th.predict(SquareWave(L, eps, delta, c, 200), friction)
    assert prediction.regime == 'sliding' and prediction.admissible
    assert_converges(continuum(friction, eps, delta, c, (120, 240)), prediction.displacement,
                     eps, (120, 240))


@pytest.mark.parametrize('friction, eps, delta', [
    (Friction(0.0, 0.0, 4.0, 1.0), 0.5, 0.25), (Friction(0.0, 0.0, 0.25, 1.0), -0.5, 0.25),
    (Friction(0.5, 0.0, 1.0, 2.0), 0.5, 0.25), (Friction(0.0, 0.8, 2.0, 1.0), -0.4, 0.25)])
def test_sliding_converges_at_first_order(friction, eps, delta):
    ns = [25, 50, 100, 200]
    want = th.predict(SquareWave(L, eps, delta, 1.0, 200), friction).displacement
    sims = continuum(friction, eps, delta, 1.0, ns)
    errors = np.abs(sims - want)
    order = -np.polyfit(np.log(ns), np.log(errors), 1)[0]
    assert 0.8 < order < 1.3, (errors, order)              # first order in L/N
    assert errors[-1] <= 0.01 * max(abs(want), delta)       # within 1% at N = 200
    # Richardson removes the first-order term: at least 70x closer on these four (the notes)
    assert abs(2.0 * sims[-1] - sims[-2] - want) * 70.0 <= errors[-1]
    # docs/paper-notes.md 4: the table of errors and orders
    quoted = CONVERGENCE[(friction.law, eps)]
    for error, text in zip(errors, quoted[:4]):
        assert_quoted(error, text)
    assert_quoted(order, quoted[4])


CONVERGENCE = {((0.0, 0.0, 4.0, 1.0), 0.5): ('1.39e-2', '6.89e-3', '3.41e-3', '1.70e-3', '1.01'),
               ((0.0, 0.0, 0.25, 1.0), -0.5): ('3.75e-3', '1.95e-3', '1.03e-3', '5.19e-4',
                                               '0.95'),
               ((0.5, 0.0, 1.0, 2.0), 0.5): ('7.28e-4', '3.46e-4', '1.49e-4', '7.48e-5', '1.11'),
               ((0.0, 0.8, 2.0, 1.0), -0.4): ('1.46e-2', '7.47e-3', '3.79e-3', '1.91e-3',
                                              '0.98')}


def test_contraction_swap_is_the_full_swap():
    # the paper's literal rule (tau_- -> -tau_+, mu_- -> mu_+ only) against the full swap
    friction, eps, delta = Friction(0.0, 0.0, 4.0, 1.0), -0.5, 0.25
    full = th.sliding_displacement(delta, L, eps, 1.0, friction)
    half = th.eq_4_22(delta, L, eps, 1.0, -friction.tau_plus, friction.mu_plus,
                      friction.mu_plus)
    sims = continuum(friction, eps, delta)
    assert_converges(sims, full, eps)
    assert abs(sims[-1] - half) > 100 * abs(sims[-1] - full)
    assert_close(full, th.eq_4_24(delta, L, eps, 2.0), delta)   # beta -> 1/beta
    # docs/paper-notes.md 1.3, Newtonian beta^2 = 4 and Bingham (0, 0.8, 2, 1)
    for got, text in zip([full, half, *sims, 2.0 * sims[1] - sims[0]],
                         ['0.105411', '0.054366', '0.104859', '0.105136', '0.105413']):
        assert_quoted(got, text)
    friction, eps = Friction(0.0, 0.8, 2.0, 1.0), -0.4
    full = th.sliding_displacement(delta, L, eps, 1.0, friction)
    half = th.eq_4_22(delta, L, eps, 1.0, -friction.tau_plus, friction.mu_plus,
                      friction.mu_plus)
    sims = continuum(friction, eps, delta)
    for got, text in zip([full, half, *sims, 2.0 * sims[1] - sims[0]],
                         ['-0.007344', '-0.098245', '-0.011131', '-0.009251', '-0.007371']):
        assert_quoted(got, text)


@pytest.mark.parametrize('friction, eps, delta', SLIDING_BINGHAM[:2] + SLIDING_BINGHAM[4:5],
                         ids=['ext', 'ext2', 'con'])
def test_sliding_stages_4_15_4_18_4_21(friction, eps, delta):
    c = 1.0
    law = (friction.tau_minus, friction.tau_plus, friction.mu_minus, friction.mu_plus)
    tm, tp, mm, mp = law if eps > 0.0 else th.contraction_swap(*law)
    stages = np.array([th.eq_4_15(delta, L, eps, c, tm, mm, mp),
                       th.eq_4_18(delta, L, eps, c, tm, mm, mp),
                       th.eq_4_21(delta, L, eps, c, tm, mm, mp)])
    # the velocities (4.13), (4.17), (4.20) integrate to the stage displacements
    stage_a = _quad(lambda t: th.eq_4_13(t, L, eps, c, tm, tp, mm, mp), 0.0, delta / c)
    stage_c = _quad(lambda t: th.eq_4_20(t, delta, L, eps, c, tm, tp, mm, mp), L / c,
                    (L + delta) / c)
    stage_b = th.eq_4_17(delta, L, eps, c, tm, tp, mm, mp) * (L - delta) / c
    # 60-point Gauss-Legendre on a rational function without a pole on the stage: to
    # rounding (measured 2.3e-15)
    assert np.allclose([stage_a, stage_b, stage_c], stages, rtol=1e-13, atol=1e-15)
    # away from (1 + eps) mu_- = mu_+ (|k| >= 0.5 here) the printed forms agree to 1e-11
    # (docs/paper-notes.md 1.4; measured 2.2e-14)
    assert abs((1 + eps) * mm - mp) >= 0.5
    printed = [th.eq_4_15_printed(delta, L, eps, c, tm, mm, mp),
               th.eq_4_21_printed(delta, L, eps, c, tm, mm, mp)]
    assert np.allclose(printed, stages[[0, 2]], rtol=1e-11, atol=1e-15)
    # and the simulated body converges to them stage by stage
    sims = []
    for n in (100, 200):
        times, _, x = sampled_run(SquareWave(L, eps, delta, c, n), friction, 10.0)
        cuts = [int(np.argmin(np.abs(times - t))) for t in (0.0, delta / c, L / c, times[-1])]
        sims.append(np.diff(x[cuts]))
    for k in range(3):
        assert_converges([sims[0][k], sims[1][k]], stages[k], eps)


def _quad(fun, a, b):
    x, w = np.polynomial.legendre.leggauss(60)
    half = 0.5 * (b - a)
    return half * float(w @ fun(a + half * (x + 1.0)))


SPECIAL = [(0.5, 2.0, 3.0, 0.4, 0.3), (1.0, 0.5, 1.0, 0.0, 0.25), (0.25, 4.0, 5.0, 1.0, 0.2)]


@pytest.mark.parametrize('eps, mu_minus, mu_plus, tau_minus, delta', SPECIAL)
def test_footnote_2_special_case_and_stability(eps, mu_minus, mu_plus, tau_minus, delta):
    c = 1.0
    assert (1.0 + eps) * mu_minus == mu_plus          # exactly the special case
    args = (delta, L, eps, c, tau_minus)
    star = th.eq_4_22_star(*args, mu_minus, mu_plus)
    # at k = 0 the stable form is the series g(0) = 1/2: footnote 2's forms, to rounding
    assert_close(th.eq_4_22(*args, mu_minus, mu_plus), star, delta, 1e-13)
    assert_close(th.eq_4_15(*args, mu_minus, mu_plus), th.eq_4_15_star(*args, mu_plus),
                 delta, 1e-13)
    assert_close(th.eq_4_21(*args, mu_minus, mu_plus), th.eq_4_21_star(*args, mu_plus),
                 delta, 1e-13)
    # continuous across it: within 1e-6, 1e-9, 1e-12 the stable form moves by O(offset)
    # (its derivative in mu_- is below 10 delta here), plus rounding
    for offset in (1e-3, 1e-6, 1e-9, 1e-12, -1e-9, -1e-6):
        moved = th.eq_4_22(*args, mu_minus * (1.0 + offset), mu_plus)
        assert abs(moved - star) <= 10.0 * abs(offset) * delta + 1e-14
    # the printed (4.22) cancels: wrong by far more than O(offset) at 1e-9 off
    printed = th.eq_4_22_printed(*args, mu_minus * (1.0 + 1e-9), mu_plus)
    stable = th.eq_4_22(*args, mu_minus * (1.0 + 1e-9), mu_plus)
    assert abs(printed - stable) > 1e-7 * delta
    if args == (0.3, L, 0.5, 1.0, 0.4):        # docs/paper-notes.md 1.4, law (0.4, 0, 2, 3)
        assert_quoted(star, '0.06')
        for offset, stable_text, printed_at_least in ((1e-6, '0.0600000933', None),
                                                      (1e-9, '0.0600000000933', 100.0),
                                                      (1e-12, None, 1e7)):
            mu = mu_minus * (1.0 + offset)
            if stable_text:
                assert_quoted(th.eq_4_22(*args, mu, mu_plus), stable_text)
            if printed_at_least:       # rounding noise, of whatever size: asserted as such
                assert abs(th.eq_4_22_printed(*args, mu, mu_plus)) > printed_at_least
        assert_quoted(th.eq_4_22_printed(*args, mu_minus * (1.0 + 1e-6), mu_plus), '0.0602103')
        with pytest.raises(ZeroDivisionError):
            th.eq_4_22_printed(*args, mu_minus, mu_plus)
    # away from it, printed and stable agree (to 1e-11: docs/paper-notes.md 1.4)
    far = mu_minus * 1.5
    assert_close(th.eq_4_22_printed(*args, far, mu_plus), th.eq_4_22(*args, far, mu_plus),
                 delta, 1e-11)


def test_footnote_2_by_simulation():
    friction, eps, delta = Friction(0.4, 0.0, 2.0, 3.0), 0.5, 0.3
    prediction = th.predict(SquareWave(L, eps, delta, 1.0, 200), friction)
    assert prediction.equation == '(4.22*)'
    assert_close(prediction.displacement,
                 th.eq_4_22_star(delta, L, eps, 1.0, 0.4, 2.0, 3.0), delta, 1e-13)
    sims = continuum(friction, eps, delta, 1.0, (100, 200))
    assert_converges(sims, prediction.displacement, eps)
    for got, text in zip([*sims, 2.0 * sims[1] - sims[0]], ['0.059613', '0.059806', '0.059999']):
        assert_quoted(got, text)            # docs/paper-notes.md 1.4
    # contraction waves: the special case is (1 + eps) mu_+ = mu_- after the swap
    friction, eps = Friction(0.0, 0.3, 1.0, 2.0), -0.5
    prediction = th.predict(SquareWave(L, eps, delta, 1.0, 200), friction)
    assert prediction.equation == '(4.22*)'
    assert_converges(continuum(friction, eps, delta, 1.0, (100, 200)), prediction.displacement,
                     eps)


@pytest.mark.parametrize('beta2', [0.25, 0.5, 1.0, 2.0, 4.0])
def test_fig7_claims(beta2):
    beta, delta = math.sqrt(beta2), 0.25 * L
    eps = np.concatenate([np.linspace(-0.999, -1e-3, 400), np.linspace(1e-3, 0.999, 400)])
    values = np.array([th.eq_4_24(delta, L, e, beta) for e in eps])
    # exactly: sign(Delta) = sign(eps ((1 + eps) b - 1)), b = beta^2 (1/beta^2 for eps < 0):
    # negative iff beta^2 - 1 < eps < 1/beta^2 - 1, never for beta >= 1
    b = np.where(eps > 0.0, beta2, 1.0 / beta2)
    k = (1.0 + eps) * b - 1.0
    away = np.abs(k) > 1e-3                 # at k = 0 the value is 0 and its sign rounding's
    assert np.array_equal(np.sign(values[away]), np.sign(eps * k)[away])
    if beta2 >= 1.0:
        assert np.all(values > 0.0)
    else:
        negative = eps[values < 0.0]
        # the first negative grid point: the grid's spacing is 2.5e-3
        assert negative.min() == pytest.approx(beta2 - 1.0, abs=3e-3)
        # docs/paper-notes.md 2.2: negative for eps in (-0.75, 3) and (-0.5, 1)
        assert (beta2 - 1.0, 1.0 / beta2 - 1.0) == {0.25: (-0.75, 3.0), 0.5: (-0.5, 1.0)}[beta2]
        assert th.eq_4_24(delta, L, 1.0 / beta2 - 1.0 - 1e-6, beta) < 0.0
        assert th.eq_4_24(delta, L, 1.0 / beta2 - 1.0 + 1e-6, beta) > 0.0
    # zero exactly at (1 + eps) b = 1: (4.22*) with tau = 0 vanishes identically
    if beta2 < 1.0:
        for special in (beta2 - 1.0, 1.0 / beta2 - 1.0):
            assert abs(th.eq_4_24(delta, L, special, beta)) < 1e-14
    # -> delta as eps -> -1 (delta + O(1 + eps), here 1e-9 with a log factor); grows without
    # bound as eps -> +inf
    assert th.eq_4_24(delta, L, -1.0 + 1e-9, beta) == pytest.approx(delta, rel=1e-6, abs=0.0)
    assert th.eq_4_24(delta, L, 1e3, beta) > 100.0 * delta
    if beta2 == 4.0:    # docs/paper-notes.md 2.2: the caption's "maximum" is not one
        assert_quoted(th.eq_4_24(0.25, L, 0.5, beta), '0.2304')
        assert_quoted(th.eq_4_24(0.99, L, 0.5, beta), '0.2700')


def test_fig7_zero_at_the_special_case_by_simulation():
    friction, eps, delta = Friction(0.0, 0.0, 0.5, 1.0), 1.0, 0.25     # (1 + eps) mu_- = mu_+
    # (4.22*) with tau = 0 vanishes identically: rounding only
    assert abs(th.predict(SquareWave(L, eps, delta, 1.0, 200), friction).displacement) < 1e-15
    assert_converges(continuum(friction, eps, delta), 0.0, eps)


@pytest.mark.parametrize('friction, eps', [(Friction(0.5, 0.0, 1.0, 2.0), 0.5),
                                           (Friction(0.0, 0.8, 2.0, 1.0), -0.4),
                                           (Friction(0.0, 0.3, 2.0, 3.0), -0.7)],
                         ids=['extension', 'contraction', 'contraction2'])
def test_sliding_past_its_bound_saturates(friction, eps):
    # (4.14)/(4.23) are necessary and sufficient for sliding; past the bound the motion is
    # mixed (regime 'none') and the displacement stays at the bound's (4.22)
    bound = th.sliding_delta_max(L, eps, 1.0, friction.tau_minus, friction.tau_plus,
                                 friction.mu_minus, friction.mu_plus)
    want = th.sliding_beyond_bound(L, eps, 1.0, friction)
    for fraction in (1.05, 1.3):
        delta = fraction * bound
        if delta >= L:
            continue
        stroke = SquareWave(L, eps, delta, 1.0, 200)
        prediction = th.predict(stroke, friction)
        assert (prediction.displacement, prediction.regime, prediction.admissible) == (
            None, 'none', False)
        sims = continuum(friction, eps, delta, 1.0, (120, 240))
        assert_converges(sims, want, eps, (120, 240))
        # and not to (4.22) carried past its bound
        printed = th.sliding_displacement(delta, L, eps, 1.0, friction)
        assert abs(2 * sims[-1] - sims[0] - printed) > 10.0 * abs(2 * sims[-1] - sims[0] - want)
        if eps == 0.5:                      # docs/paper-notes.md 2.5, law (0.5, 0, 1, 2)
            assert_quoted(delta, {1.05: '0.6', 1.3: '0.743'}[fraction])
            for got, text in zip([*sims, 2.0 * sims[1] - sims[0], want, printed],
                                 ['0.199125', '0.199374', '0.199623', '0.199616',
                                  {1.05: '0.2122', 1.3: '0.2780'}[fraction]]):
                assert_quoted(got, text)


# ----------------------------------------------------------------------------------------
# Table 2 and predict()
# ----------------------------------------------------------------------------------------


def test_table2_modes_exclude_each_other():
    rng = np.random.default_rng(5)
    for _ in range(2000):
        law = rng.uniform(0.0, 2.0, 4) * (rng.uniform(size=4) < 0.7)
        if not law.any():
            continue
        friction = Friction(*law)
        eps = rng.choice([rng.uniform(-0.99, -0.01), rng.uniform(0.01, 2.0)])
        delta, c = rng.uniform(0.01, 0.99), rng.uniform(0.1, 5.0)
        tm, tp, mm, mp = law
        stick = (delta <= delta_max(friction, eps, c)
                 and (tp if eps > 0 else tm) != 0.0)
        slide = (th.eq_4_14(delta, L, eps, c, tm, tp, mp) if eps > 0
                 else th.eq_4_23(delta, L, eps, c, tm, tp, mm))
        assert not (stick and slide)
        regime = th.table2_regime(eps, delta, L, c, friction)
        assert regime == ('stick-slip' if stick else 'sliding' if slide else 'none')


def test_predict_shapes():
    friction = Friction(0.0, 0.0, 4.0, 1.0)
    for stroke in (PeristalticWave(L, 0.3, 0.5, 1.0, 10),
                   Polygon(((1.0, 1.0), (1.2, 1.0), (1.2, 1.3)), 1.0)):
        assert th.predict(stroke, friction) == th.Prediction(None, 'none', 'none', False,
                                                             th.predict(stroke, friction).note)
    note = th.predict(SquareWave(L, 0.5, 0.25, 1.0, 30), friction).note
    assert 'continuum' in note and 'N = 30' in note
    none = th.predict(SquareWave(L, 0.5, 0.25, 1.0, 30), Friction(1.0, 0.1, 1.0, 1.0))
    assert (none.displacement, none.regime, none.equation, none.admissible) == (
        None, 'none', 'none', False)
    breath = th.predict(Breathing(L, 0.3, 1.0), friction)
    assert (breath.regime, breath.equation, breath.admissible) == ('sliding', '(3.17)', True)


# ----------------------------------------------------------------------------------------
# Peristaltic waves: no closed form in the paper; a hand-computed case and a symmetry
# ----------------------------------------------------------------------------------------


@pytest.mark.parametrize('friction', LAWS, ids=law_id)
@pytest.mark.parametrize('eps', [0.3, -0.4])
def test_a_one_segment_peristaltic_wave_is_a_breather(friction, eps):
    # N = 1: l(t) = L (1 + eps sin^2(pi (c t - L/2) / lambda)), a breather of delta = eps L
    # and period lambda/c started off its phase: Table 1 over the schedule, exactly
    wavelength, speed = 0.5, 2.0
    stroke = PeristalticWave(L, eps, wavelength, speed, 1)
    for rate in (40.0, 97.0):
        assert_close(simulate(stroke, friction, rate),
                     table1_over_schedule(stroke, friction, rate), abs(eps) * L)
    # and the sampled history converges at second order in the step (the peak is not a
    # sample) to the cycle of the sin^2 stroke, whose phase does not matter over a period
    want = th.breathing_displacement(eps * L, wavelength / speed, friction)
    errors = [table1_over_samples(stroke, friction, n * speed / wavelength) - want
              for n in (4000, 8000)]
    if abs(errors[1]) > 1e-12 * abs(eps):              # else the step is past rounding
        assert 3.8 < errors[0] / errors[1] < 4.2, errors
    assert abs(4.0 * errors[1] - errors[0]) / 3.0 <= 1e-10 * abs(eps)


@pytest.mark.parametrize('friction', LAWS, ids=law_id)
@pytest.mark.parametrize('n, eps', [(6, 0.3), (10, -0.3), (3, 0.8)])
def test_a_peristaltic_wave_mirrored_is_the_mirrored_motion(friction, n, eps):
    # x -> -x: the law mirrored (minus and plus swap), the segments reversed (the wave
    # runs towards -x); the mirrored left end is -x2 = -(x1 + l - l(0)) at every setpoint
    assert_mirrored(PeristalticWave(L, eps, 0.5, 1.0, n), friction, 40.0, EXACT)


# ----------------------------------------------------------------------------------------
# Properties of the exact simulator
# ----------------------------------------------------------------------------------------

law_values = st.tuples(*[st.sampled_from([0.0, 0.3, 1.0, 2.5])] * 4).filter(any)
PROPERTY = settings(max_examples=40, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])


def random_polygon(seed, n, k):
    rng = np.random.default_rng(seed)
    return tuple(map(tuple, rng.uniform(0.2, 1.5, (k, n)))), float(rng.uniform(0.2, 3.0))


@PROPERTY
@given(law=law_values, seed=st.integers(0, 2 ** 31), n=st.integers(1, 6),
       k=st.integers(2, 6))
def test_mirroring_mirrors_the_motion(law, seed, n, k):
    vertices, period = random_polygon(seed, n, k)
    friction = Friction(*law)
    stroke = Polygon(vertices, period)
    mirror = Polygon(tuple(v[::-1] for v in vertices), period)
    _, lengths, x = sampled_run(stroke, friction, 1e-9)
    _, _, x_mirror = sampled_run(mirror, friction.mirrored(), 1e-9)
    # the mirrored left end is -x2 = -(x1 + l): x1' = -(x1 + l - l(0))
    right_end = x + lengths.sum(axis=1) - lengths[0].sum()
    # |x1| is at most the path's length in shape space: exact to EXACT of it
    path = np.abs(np.diff(lengths, axis=0)).sum()
    assert np.allclose(x_mirror, -right_end, rtol=0.0, atol=EXACT * path)


@PROPERTY
@given(law=law_values, seed=st.integers(0, 2 ** 31), n=st.integers(1, 6),
       factor=st.sampled_from([1e-3, 0.5, 7.0, 1e4]))
def test_scaling_the_law_changes_nothing(law, seed, n, factor):
    vertices, period = random_polygon(seed, n, 4)
    friction = Friction(*law)
    stroke = Polygon(vertices, period)
    _, lengths, x = sampled_run(stroke, friction, 1e-9)
    _, _, scaled = sampled_run(stroke, friction.scaled(factor), 1e-9)
    path = np.abs(np.diff(lengths, axis=0)).sum()         # |x1| <= the path's length
    assert np.allclose(scaled, x, rtol=0.0, atol=EXACT * path)


@PROPERTY
@given(tau=st.sampled_from([0.0, 0.5, 2.0]), mu=st.sampled_from([0.0, 1.0, 3.0]),
       seed=st.integers(0, 2 ** 31), n=st.integers(1, 8), delta=st.floats(-0.9, 3.0),
       rate=st.floats(0.5, 20.0))
def test_odd_law_breathing_goes_nowhere(tau, mu, seed, n, delta, rate):
    if tau == mu == 0.0 or abs(delta) < 1e-3:
        return
    friction = Friction(tau, tau, mu, mu)
    period = float(np.random.default_rng(seed).uniform(0.1, 10.0))
    stroke = Breathing(L, delta, period, n)
    times, lengths, x = sampled_run(stroke, friction, rate / period, 2)
    total = lengths.sum(axis=1)
    # x1dot = -ldot/2 at every instant (s_bar = l/2), so no net displacement
    assert np.allclose(x, -(total - total[0]) / 2.0, rtol=0.0, atol=EXACT * (1 + abs(delta)))
    assert th.predict(stroke, friction).displacement == pytest.approx(0.0, abs=1e-14)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(law=law_values, seed=st.integers(0, 2 ** 31), n=st.integers(1, 200),
       rigid=st.floats(0.0, 0.9))
def test_solve_velocity_balances(law, seed, n, rigid):
    rng = np.random.default_rng(seed)
    friction = Friction(*law)
    lengths = rng.uniform(0.01, 2.0, n)
    rates = rng.normal(0.0, 1.0, n) * (rng.uniform(size=n) >= rigid)
    u = solve_velocity(lengths, rates, friction)
    low, high = force_bounds(lengths, rates, friction, u)
    # the force's terms are at most scale; the balance holds to rounding of N of them
    scale = lengths.sum() * (max(law[:2]) + max(law[2:]) * (abs(u) + np.abs(rates).sum()))
    assert low <= EXACT * scale and high >= -EXACT * scale, (u, low, high)
