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

"""Property-based tests: force balance, integration, params, setpoint handling."""

import math
import os
import tempfile

from builtin_interfaces.msg import Time as StampMsg
from crawler_ros.core import batch, kernel, params as schema
from crawler_ros.core.balance import force_bounds, solve_velocity
from crawler_ros.core.friction import Friction
from crawler_ros.core.integrate import integrate_interval
from crawler_ros.core.schedule import (batch_cycle_displacements, interval_displacements, NS,
                                       run_cycles, Schedule)
from crawler_ros.core.strokes import Polygon, SquareWave
from crawler_ros.nodes.simulator import check_setpoint, Simulator
from hypothesis import given, reject, settings, strategies as st
import numpy as np
import pytest
import rclpy
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
import yaml

# Derandomized (the same examples every run) and no example database in the checkout.
FUZZ = settings(derandomize=True, deadline=None, database=None, max_examples=200)
EPS = np.finfo(float).eps


# ----------------------------------------------------------------------------------------
# Strategies
# ----------------------------------------------------------------------------------------

COEFFICIENT = st.one_of(st.just(0.0), st.floats(1e-3, 1e3), st.sampled_from([1e-9, 1e9]))
LAWS = st.tuples(COEFFICIENT, COEFFICIENT, COEFFICIENT, COEFFICIENT).filter(any).map(
    lambda c: Friction(*c))
DRY_LAWS = st.tuples(COEFFICIENT, COEFFICIENT).filter(any).map(lambda c: Friction(*c))
LENGTH = st.floats(0.0, 10.0, exclude_min=True)
# Rigid segments (zeros), tied breakpoints (small integers), and magnitudes spread over
# sixteen decades within one body; the overall magnitude of a body's rates is varied
# separately (SCALE).
RATE = st.one_of(st.just(0.0), st.integers(-3, 3).map(float),
                 st.builds(lambda s, m, e: s * m * 10.0 ** e, st.sampled_from([-1.0, 1.0]),
                           st.floats(1.0, 10.0), st.integers(-8, 8)))
SCALE = st.integers(-12, 12).map(lambda e: 10.0 ** e)


@st.composite
def bodies(draw):
    """Draw (lengths, rates): small bodies value by value, large ones from a seed."""
    if draw(st.booleans()):
        n = draw(st.integers(1, 30))
        lengths = draw(st.lists(LENGTH, min_size=n, max_size=n))
        rates = draw(st.lists(RATE, min_size=n, max_size=n))
        return np.array(lengths), np.array(rates) * draw(SCALE)
    # up to 1000 segments: drawing each value would be slow and shrink no better
    n = draw(st.integers(25, 1000))
    rng = np.random.default_rng(draw(st.integers(0, 2 ** 32 - 1)))
    style = draw(st.sampled_from(['normal', 'wide', 'ties', 'few']))
    lengths = 10.0 * (1.0 - rng.random(n))  # in (0, 10]
    if style == 'normal':
        rates = rng.normal(size=n)
    elif style == 'wide':
        rates = rng.normal(size=n) * 10.0 ** rng.uniform(-2.0, 2.0, n)
    elif style == 'ties':
        rates = rng.integers(-2, 3, n).astype(float)
    else:  # a few moving segments among rigid ones (the square wave's reduced path)
        rates = np.zeros(n)
        moving = rng.choice(n, int(rng.integers(1, 6)), replace=False)
        rates[moving] = rng.normal(size=len(moving))
    rates[rng.random(n) < draw(st.floats(0.0, 1.0))] = 0.0
    return lengths, rates * draw(SCALE)


# ----------------------------------------------------------------------------------------
# An independent evaluation of the total friction force, eq. (2.6)
# ----------------------------------------------------------------------------------------


def point_velocities(rates, u):
    """Velocities of the N + 1 joints: u plus the cumulative sums of the rates (2.5)."""
    return u + np.concatenate([[0.0], np.cumsum(rates)])


def force_ends(lengths, rates, friction, u):
    """
    Return (F(u+), F(u-)), the ends of the set-valued total force at left-end velocity u.

    Velocity is linear along each affine segment, so the part of it sliding backwards is
    the fraction -lo / (hi - lo) of its length, at mean velocity lo / 2; the rest slides
    forwards at mean velocity hi / 2. A rigid segment at rest contributes [-tau_+, tau_-].
    """
    tm, tp, mm, mp = (friction.tau_minus, friction.tau_plus, friction.mu_minus,
                      friction.mu_plus)
    v = point_velocities(rates, u)
    lo, hi = np.minimum(v[:-1], v[1:]), np.maximum(v[:-1], v[1:])
    width = hi - lo
    with np.errstate(divide='ignore', invalid='ignore', over='ignore'):
        back = np.where(width > 0.0, np.clip(-lo / width, 0.0, 1.0), lo < 0.0)
    back_force = tm - mm * 0.5 * np.minimum(lo, 0.0) - mm * 0.5 * np.minimum(hi, 0.0)
    front_force = -tp - mp * 0.5 * np.maximum(lo, 0.0) - mp * 0.5 * np.maximum(hi, 0.0)
    phi = back * back_force + (1.0 - back) * front_force
    at_rest = (width == 0.0) & (lo == 0.0)
    lower = math.fsum(lengths * np.where(at_rest, -tp, phi))
    upper = math.fsum(lengths * np.where(at_rest, tm, phi))
    return lower, upper


def force_tolerance(lengths, rates, friction, u):
    """
    Return (force tolerance, velocity reach): 1e-9 of the largest force terms.

    Not the 1e-12 of the exactness claims (test_exactness, test_theory: ordinary inputs):
    these bodies mix rates over sixteen decades and laws over eighteen, and u + V_k is
    rounded at the largest velocity, so F at the root is known to that rounding times
    the largest drag, about 1e-9 of the largest term at the spreads drawn here.
    """
    reach = abs(u) + float(np.abs(point_velocities(rates, 0.0)).max())
    scale = math.fsum(lengths) * (friction.tau_minus + friction.tau_plus + (
        friction.mu_minus + friction.mu_plus) * reach)
    return 1e-9 * scale, reach


def assert_balances(lengths, rates, friction, u):
    """Assert 0 in F(u), up to the rounding of u + V_k and a relative force tolerance."""
    assert math.isfinite(u), u
    tol, reach = force_tolerance(lengths, rates, friction, u)
    # u + V_k is rounded at the scale of the largest velocity: F may jump over 0 there
    slack = 4.0 * EPS * reach
    low, _ = force_ends(lengths, rates, friction, u + slack)
    _, high = force_ends(lengths, rates, friction, u - slack)
    assert low <= tol and high >= -tol, (friction, u, low, high, tol)


# ----------------------------------------------------------------------------------------
# 1. Force balance
# ----------------------------------------------------------------------------------------


@FUZZ
@given(LAWS, bodies())
def test_solved_velocity_balances_the_friction(friction, body):
    lengths, rates = body
    u = solve_velocity(lengths, rates, friction)
    assert_balances(lengths, rates, friction, u)
    # the root lies between the extreme breakpoints -max V and -min V
    offsets = point_velocities(rates, 0.0)
    assert -offsets.max() <= u <= -offsets.min(), (u, offsets.min(), offsets.max())


@FUZZ
@given(LAWS, bodies(), st.floats(0.0, 1.0))
def test_both_brackets_balance_the_body_at_a_time_within_its_interval(friction, body, part):
    # the kernel's two ways to the root of F(., s) (the walk for up to SMALL elements,
    # bisection for more) at a time s > 0, where the weights are lengths + s rates
    lengths, rates = body
    law = friction.law
    if kernel.free_side(*law) != 0:
        reject()    # a free side has no bracket: the extreme breakpoint is the answer
    shrinking = rates < 0.0
    reach = (lengths[shrinking] / -rates[shrinking]).min() if shrinking.any() else 1.0
    s = 0.9 * part * reach
    floats, ints = kernel.workspace(len(rates))
    m, mean, spread = kernel.elements(lengths, rates, *law, floats)
    now = lengths + s * rates
    walk = lambda m, f, ix, *args: kernel._walk(m, f, *args, mean)    # noqa: E731
    # on an ill-conditioned body the polynomial form loses digits near the root, and the
    # balance checks the root the stable way (_verified): there both ways must agree only
    stable = not kernel._ill_conditioned(m, spread)
    found = []
    for locate in ((walk, kernel._bisect) if m <= kernel.SMALL else (kernel._bisect,)):
        stick, p, low, high, piece = locate(m, floats, ints, s, law[2], law[3])
        assert low == low, locate    # the walk ends within its budget
        u = p if stick else kernel._piece_root(piece, s, low, high)
        if stable:
            assert_balances(now, rates, friction, u)
        if not stick:
            # a piece is a piece: no breakpoint -V_k inside it
            offsets = -point_velocities(rates, 0.0)
            assert not np.any((offsets > low) & (offsets < high)), (low, high)
        found.append(u)
    # the same velocity (to the rounding of force_tolerance, in velocity), or two where F is
    # within rounding of 0 between them
    tol, reach = force_tolerance(now, rates, friction, max(found, key=abs))
    low, high = min(found), max(found)
    assert high - low <= 1e-9 * reach or all(
        abs(x) <= tol for u in np.linspace(low, high, 7)
        for x in force_ends(now, rates, friction, u)), found


@settings(FUZZ, max_examples=100)
@given(LAWS, bodies(), st.lists(st.floats(-1.0, 1.0), min_size=1, max_size=20))
def test_total_force_is_non_increasing_and_matches_force_bounds(friction, body, picks):
    lengths, rates = body
    offsets = point_velocities(rates, 0.0)
    reach = float(np.abs(offsets).max()) + 1.0
    # probe at breakpoints (where F kinks or jumps) and between them
    probes = sorted(set([-float(v) for v in offsets[:: max(1, len(offsets) // 20)]]
                        + [p * reach for p in picks]))
    ends = [force_ends(lengths, rates, friction, u) for u in probes]
    tol, _ = force_tolerance(lengths, rates, friction, reach)
    for (low, high), u in zip(ends, probes):
        assert low <= high + tol, (u, low, high)
        theirs = force_bounds(lengths, rates, friction, u)
        assert theirs == pytest.approx((low, high), abs=tol), (u, theirs, low, high)
    for (_, high_next), (low, _) in zip(ends[1:], ends[:-1]):
        assert high_next <= low + tol, (high_next, low)


@FUZZ
@given(LAWS, bodies())
def test_mirrored_body_moves_the_mirrored_way(friction, body):
    # x -> -x with the segments in reverse order: the new left end is the old right
    # end, so u' = -(u + V_N); the law's minus and plus sides swap (section 2)
    lengths, rates = body
    mirrored = solve_velocity(lengths[::-1], rates[::-1], friction.mirrored())
    back = -(mirrored + float(np.cumsum(rates[::-1])[-1]))
    assert_balances(lengths, rates, friction, back)


@FUZZ
@given(DRY_LAWS, bodies(), st.floats(1e-6, 1e6))
def test_dry_friction_is_rate_independent(friction, body, factor):
    lengths, rates = body
    u = solve_velocity(lengths, rates, friction)
    scaled = solve_velocity(lengths, rates * factor, friction)
    assert_balances(lengths, rates * factor, friction, u * factor)
    assert_balances(lengths, rates, friction, scaled / factor)


@FUZZ
@given(LAWS, bodies(), st.floats(1e-6, 1e6))
def test_scaling_the_law_leaves_the_velocity(friction, body, factor):
    lengths, rates = body
    u = solve_velocity(lengths, rates, friction)
    scaled = solve_velocity(lengths, rates, friction.scaled(factor))
    assert_balances(lengths, rates, friction.scaled(factor), u)
    assert_balances(lengths, rates, friction, scaled)


@FUZZ
@given(LAWS, bodies(), st.integers(-20, 20))
def test_power_of_two_scalings_are_exact(friction, body, power):
    # a factor 2^k changes no rounding: the solver must give the scaled answer exactly
    lengths, rates = body
    factor = 2.0 ** power
    u = solve_velocity(lengths, rates, friction)
    assert solve_velocity(lengths, rates, friction.scaled(factor)) == u
    if friction.is_dry:
        assert solve_velocity(lengths, rates * factor, friction) == u * factor


# 31 segments of length 1, dry law (1, 0.5): rates 1e8 and 1e-8 in one body. The binned
# path (N > 24 with many moving segments) returns the breakpoint -99999999.0, where
# F = +0.85 (force_bounds); the reference _solve_table finds -99999998.7166..., F ~ 0.
WIDE_BINNED = [0.0, 0.0, 0.0, 1e8, -1.0, 1e-8, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, -1e7, 1e7, 0.1,
               1.0, 0.0, 0.0, 10.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0,
               -1.0]


@pytest.mark.parametrize('lengths, rates, friction', [
    (np.ones(31), np.array(WIDE_BINNED), Friction(1.0, 0.5)),
    # small path (<= 24 elements): returns the breakpoint 1e9, where F = 16729.5
    (np.array([1.0, 2.0, 12.0]), np.array([-1e9, -3.0, 0.0]), Friction(0.0, 1.5, 429.0)),
], ids=['binned', 'small'])
def test_wide_rate_spreads_keep_the_balance(lengths, rates, friction):
    assert_balances(lengths, rates, friction, solve_velocity(lengths, rates, friction))


def test_a_newtonian_breather_on_a_very_directional_law_keeps_its_beta():
    # (3.16): u = -ldot / (1 + beta), beta = sqrt(mu_- / mu_+) = 1e-9; returns -1.0
    u = solve_velocity([1.0], [1.0], Friction(0.0, 0.0, 1e-9, 1e9))
    assert u == pytest.approx(-1.0 / (1.0 + 1e-9), rel=1e-12, abs=0.0)   # exact: a closed form


@pytest.mark.parametrize('call', [
    lambda: solve_velocity([1.0], [5e-324], Friction(0.0, 0.0, 0.4, 0.4)),
    lambda: integrate_interval([1.0], [1.0 + 2.0 ** -52], 1e9,
                               Friction(0.0, 0.0, 1e-300, 2e-300)),
], ids=['solve_velocity', 'integrate_interval'])
def test_a_newtonian_breather_with_an_underflowing_drag_has_a_velocity(call):
    assert math.isfinite(call())


# ----------------------------------------------------------------------------------------
# 2. Integration over piecewise-linear histories
# ----------------------------------------------------------------------------------------


@st.composite
def polygons(draw):
    """Draw a closed polygon stroke: 2..5 random positive shapes of 1..6 segments."""
    n = draw(st.integers(1, 6))
    vertex = st.lists(st.floats(1e-3, 10.0), min_size=n, max_size=n)
    vertices = draw(st.lists(vertex, min_size=2, max_size=5))
    try:
        return Polygon(vertices, draw(st.floats(1e-6, 1e3)))
    except ValueError:  # two consecutive shapes are equal: not a stroke
        reject()


@st.composite
def square_waves(draw):
    """Draw a square wave: strain in (-1, 10], width in (0, L), 1..60 segments."""
    length = draw(st.floats(1e-3, 10.0))
    epsilon = draw(st.floats(-1.0, 10.0, exclude_min=True).filter(bool))
    width = draw(st.floats(0.0, 1.0, exclude_min=True, exclude_max=True)) * length
    try:
        return SquareWave(length, epsilon, width, draw(st.floats(1e-3, 1e3)),
                          draw(st.integers(1, 60)))
    except ValueError:  # the width rounded up to the length
        reject()


def assert_bounded_step(step, start, end):
    """
    Assert a finite step of x1 no larger than the total length change.

    u lies between -max V and -min V (the extreme breakpoints), so |u| <= sum |rates|
    at every instant, and |step| <= sum |end - start| over the interval.
    """
    assert math.isfinite(step), step
    change = math.fsum(np.abs(np.asarray(end) - np.asarray(start)))
    # no point moves more than the lengths change, but for rounding
    assert abs(step) <= change * (1.0 + 1e-12), (step, change)


@settings(FUZZ, max_examples=100)
@given(st.one_of(polygons(), square_waves()), LAWS, st.integers(1, 40))
def test_piecewise_linear_strokes_integrate_to_finite_steps(stroke, friction, per_cycle):
    schedule = Schedule.of(stroke, per_cycle / stroke.period)
    # lengths are linear between setpoints: positive at the setpoints is positive along
    assert np.all(np.isfinite(schedule.lengths)) and np.all(schedule.lengths > 0.0)
    dense = stroke.lengths(np.linspace(0.0, stroke.period, 101))
    assert np.all(np.isfinite(dense)) and np.all(dense > 0.0)
    steps = interval_displacements(schedule, friction)
    for j, step in enumerate(steps):
        assert_bounded_step(step, schedule.sample(j)[0], schedule.sample(j + 1)[0])


@pytest.mark.filterwarnings('ignore::RuntimeWarning')  # numpy on the absurd inputs
@pytest.mark.parametrize('stroke', [
    SquareWave(1.0, 0.2, 1e-10, 1.0, 1),  # ZeroDivisionError in integrate_interval
    SquareWave(1.0, 0.2, 1e-10, 1.0, 4),  # KeyError: nan in SmallForce
    Polygon([(1.0,), (2.0,), (1.0 + 1e-10,)], 1.0),  # the closing leg lasts 0.05 ns
], ids=['square_wave_1', 'square_wave_4', 'polygon'])
def test_a_kink_half_a_nanosecond_before_the_period_end_is_integrable(stroke):
    schedule = Schedule.of(stroke, 20.0)
    assert np.all(np.isfinite(interval_displacements(schedule, Friction(3.0, 1.0))))


@st.composite
def intervals(draw):
    """Draw (start, end, duration): positive lengths that move linearly, some not at all."""
    n = draw(st.integers(1, 200))
    rng = np.random.default_rng(draw(st.integers(0, 2 ** 32 - 1)))
    start = 10.0 * (1.0 - rng.random(n))
    moving = rng.random(n) < draw(st.floats(0.0, 1.0))
    # strains up to e^(+-3) in one interval: a jump as well as a smooth step
    end = start * np.exp(rng.normal(size=n) * draw(st.floats(1e-6, 1.0)) * moving)
    return start, end, draw(st.floats(1e-9, 1e6))


@FUZZ
@given(LAWS, intervals())
def test_an_interval_integrates_to_a_bounded_finite_step(friction, interval):
    start, end, duration = interval
    step = integrate_interval(start, end, duration, friction)
    assert_bounded_step(step, start, end)


# Laws whose coefficients span up to six decades: across 18 (mu_- = 1e-9, mu_+ = 1e9) the
# N >= 2 quadratic loses about 1e-8 relative, beyond this test's 1e-9 (docs/reliability.md)
MODERATE = st.one_of(st.just(0.0), st.floats(1e-3, 1e3))
MODERATE_LAWS = st.tuples(MODERATE, MODERATE, MODERATE, MODERATE).filter(any).map(
    lambda c: Friction(*c))


@FUZZ
@given(MODERATE_LAWS, intervals(), st.floats(1e-3, 1e3))
def test_interval_symmetries(friction, interval, factor):
    start, end, duration = interval
    step = integrate_interval(start, end, duration, friction)
    # |step| <= the lengths' change; the laws span six decades (MODERATE, above): 1e-9 of it
    tol = 1e-9 * math.fsum(np.abs(end - start))
    # mirrored and reversed: the new left end is the old right end, x -> -x
    mirrored = integrate_interval(start[::-1], end[::-1], duration, friction.mirrored())
    growth = math.fsum(end) - math.fsum(start)
    assert -(mirrored + growth) == pytest.approx(step, abs=tol)
    # only the ratios of the coefficients matter
    scaled = integrate_interval(start, end, duration, friction.scaled(factor))
    assert scaled == pytest.approx(step, abs=tol)
    if friction.is_dry:
        # dry friction is rate independent: a slower interval moves the same
        slower = integrate_interval(start, end, duration * factor, friction)
        assert slower == pytest.approx(step, abs=tol)


# ----------------------------------------------------------------------------------------
# 2b. The batch: B bodies in one call are B single bodies, to the last bit
# ----------------------------------------------------------------------------------------


@st.composite
def batches(draw):
    """Draw B rows of one N: start and end lengths (B, N), durations (B,), laws (B,)."""
    n = draw(st.integers(1, 60))
    rows = draw(st.integers(1, 12))
    rng = np.random.default_rng(draw(st.integers(0, 2 ** 32 - 1)))
    start = 10.0 * (1.0 - rng.random((rows, n)))
    moving = rng.random((rows, n)) < draw(st.floats(0.0, 1.0))
    end = start * np.exp(rng.normal(size=(rows, n)) * draw(st.floats(1e-6, 1.0)) * moving)
    if draw(st.booleans()):
        end[0] = start[0] * 1.3     # a breather row
    durations = 10.0 ** rng.uniform(-9.0, 6.0, rows)
    laws = draw(st.lists(LAWS, min_size=rows, max_size=rows))
    return start, end, durations, laws


@settings(FUZZ, max_examples=100)
@given(batches())
def test_batch_step_is_integrate_interval_row_by_row(drawn):
    start, end, durations, laws = drawn
    steps = batch.step(start, end, durations, laws)
    for row, law in enumerate(laws):
        want = integrate_interval(start[row], end[row], float(durations[row]), law)
        assert steps[row] == want or (math.isnan(want) and math.isnan(steps[row]))
        assert_bounded_step(steps[row], start[row], end[row])


@settings(FUZZ, max_examples=100)
@given(st.lists(LAWS, min_size=1, max_size=6), st.lists(bodies(), min_size=1, max_size=6))
def test_batch_velocities_balance_and_equal_solve_velocity(laws, drawn):
    n = len(drawn[0][0])
    rows = [(lengths, rates) for lengths, rates in drawn if len(lengths) == n]
    lengths = np.array([r[0] for r in rows])
    rates = np.array([r[1] for r in rows])
    laws = (laws * len(rows))[:len(rows)]
    got = batch.velocities(lengths, rates, laws)
    for row, law in enumerate(laws):
        assert got[row] == solve_velocity(lengths[row], rates[row], law)
        assert_balances(lengths[row], rates[row], law, got[row])


@FUZZ
@given(MODERATE_LAWS, batches(), st.floats(1e-3, 1e3))
def test_batch_step_symmetries(friction, drawn, factor):
    # one call holds each row, its mirror, its scaled law and (dry) its slower twin
    start, end, durations, _ = drawn
    rows = len(durations)
    laws = ([friction] * rows + [friction.mirrored()] * rows
            + [friction.scaled(factor)] * rows + [friction] * rows)
    steps = batch.step(np.concatenate([start, start[:, ::-1], start, start]),
                       np.concatenate([end, end[:, ::-1], end, end]),
                       np.concatenate([durations] * 3 + [durations * factor]), laws)
    direct, mirrored, scaled, slower = steps.reshape(4, rows)
    for row in range(rows):
        # (and the rounding of the growth: a difference of two sums of the lengths)
        tol = 1e-9 * math.fsum(np.abs(end[row] - start[row])) + 4.0 * EPS * math.fsum(end[row])
        growth = math.fsum(end[row]) - math.fsum(start[row])
        assert -(mirrored[row] + growth) == pytest.approx(direct[row], abs=tol)
        assert scaled[row] == pytest.approx(direct[row], abs=tol)
        if friction.is_dry:
            assert slower[row] == pytest.approx(direct[row], abs=tol)


@settings(FUZZ, max_examples=60)
@given(st.lists(st.one_of(polygons(), square_waves()), min_size=1, max_size=4), LAWS,
       st.integers(1, 40))
def test_batch_cycles_are_the_schedule_cycles(strokes, friction, per_cycle):
    # strokes of different N and periods in one call, each sampled by its own schedule
    rate = per_cycle / strokes[0].period
    got = batch_cycle_displacements(strokes, friction, rate)
    for stroke, value in zip(strokes, got):
        schedule = Schedule.of(stroke, rate)
        assert value == run_cycles(schedule, friction, 1)[-1]
        following = np.roll(schedule.lengths, -1, axis=0)
        change = math.fsum(np.abs(following - schedule.lengths).ravel())
        assert_bounded_step(value, [0.0], [change])


# ----------------------------------------------------------------------------------------
# 3. Params: every failure is a ParamError with a one-line message
# ----------------------------------------------------------------------------------------

NAMES = sorted(schema.SPECS)
# Keys and strings with YAML tags and line breaks are tried one by one in
# test_params_errors_found_by_fuzzing_are_param_errors below.
KEY = st.text(st.sampled_from('abcdefgxyz_./*- 019'), min_size=1, max_size=12)
WORD = st.text(st.characters(blacklist_characters='!\n\r\x85\u2028\u2029',
                             blacklist_categories=('Cs', 'Cc')), max_size=12)
NUMBER = st.one_of(st.floats(-1e100, 1e100).filter(lambda v: v == 0.0 or abs(v) >= 1e-100),
                   st.integers(-10 ** 6, 10 ** 6),
                   st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, 1.0, 0.5]))
SCALAR = st.one_of(NUMBER, st.booleans(), st.none(), WORD,
                   st.sampled_from(schema.GAIT_TYPES + schema.STORAGES))
VALUE = st.one_of(SCALAR, st.lists(SCALAR, max_size=6))


def typed_value(name):
    """Values of a parameter's own type, mostly near its valid range."""
    spec = schema.SPECS[name]
    default = spec.default
    if isinstance(default, bool):
        return st.booleans()
    if isinstance(default, int):
        return st.integers(int(spec.low) - 1, min(int(spec.high), 1000) + 1)
    if isinstance(default, float):
        low = -10.0 if spec.low is None else float(spec.low)
        # just above a bound too (a wave speed of 5e-324 has an infinite period)
        return st.one_of(st.floats(low, low + 20.0), st.floats(-1e100, 1e100),
                         st.just(low + 5e-324))
    if isinstance(default, str):
        return st.sampled_from(spec.choices) if spec.choices else WORD
    return st.lists(st.floats(1e-3, 10.0), max_size=12)


OVERRIDE = st.sampled_from(NAMES).flatmap(lambda n: st.tuples(st.just(n), typed_value(n)))


def assert_param_error(call):
    """
    Call; return its result, or None if it raised a ParamError with a one-line message.

    For inputs that may be valid or not; an input known to be bad goes through
    assert_rejected, where returning is a failure.
    """
    try:
        return call()
    except schema.ParamError as error:
        text = str(error)
        assert text.strip() and '\n' not in text, repr(text)
        return None


def assert_rejected(call):
    """Assert that call raises a ParamError with a one-line message naming what is wrong."""
    with pytest.raises(schema.ParamError) as error:
        call()
    text = str(error.value)
    assert text.strip() and '\n' not in text, repr(text)
    return text


def nest(flat):
    """Turn dotted names into the nested mapping of a ROS 2 params file."""
    tree = {}
    for name, value in flat.items():
        *parents, leaf = name.split('.')
        node = tree
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    return tree


def load_text(data: bytes):
    """Write data to a params file and load it; the file is removed afterwards."""
    handle, path = tempfile.mkstemp(suffix='.yaml')
    try:
        with os.fdopen(handle, 'wb') as stream:
            stream.write(data)
        return schema.load_file(path)
    finally:
        os.unlink(path)


def assert_usable(params):
    """Assert that resolved parameters build a friction and a stroke of positive lengths."""
    friction = schema.build_friction(params)
    assert isinstance(friction, Friction)
    stroke = schema.build_stroke(params)
    times = np.concatenate([stroke.kinks(), np.linspace(0.0, stroke.period, 17)])
    lengths = stroke.lengths(times)
    assert lengths.shape == (len(times), params['body.segments'])
    assert np.all(np.isfinite(lengths)) and np.all(lengths > 0.0), (stroke, lengths.min())


# a few fragments of params files, shuffled into YAML-ish text
FRAGMENTS = ['/**:', 'simulator:', 'ros__parameters:', 'body:', 'gait:', 'friction:',
             'length:', 'segments:', 'type:', 'vertices:', 'tau_minus:', 'use_sim_time:',
             'body.length:', '1.0', '2', '-3', '.nan', '-.inf', '1e400', 'breathing', 'polygon',
             'true', '~', 'null', '[', ']', '{', '}', ',', ':', '-', '"', "'", '#', '&a', '*a',
             '<<:', '---', '...', '\n', '\n  ', '\n    ', ' ', '\t', '%YAML 1.1', '|', '>']


@FUZZ
@given(st.one_of(
    st.lists(st.integers(0, 127), max_size=200).map(bytes),  # ASCII bytes, controls too
    st.text(st.characters(blacklist_categories=('Cs',)), max_size=200).map(str.encode),
    st.lists(st.sampled_from(FRAGMENTS), max_size=40).map(lambda f: ''.join(f).encode())))
def test_a_params_file_of_random_text_loads_or_raises_param_error(data):
    flat = assert_param_error(lambda: load_text(data))
    if flat is not None:
        assert all(schema.check_value(k, v) == v for k, v in flat.items())


# mostly well-formed files of typed values (some out of range), then any structure
DOCUMENT = st.one_of(
    st.dictionaries(st.sampled_from(['/**', 'simulator', '/crawler/gait_generator']),
                    st.lists(OVERRIDE, max_size=6).map(
                        lambda o: {'ros__parameters': nest(dict(o))}), min_size=1, max_size=2),
    st.dictionaries(st.one_of(st.just('/**'), KEY), st.one_of(
        st.dictionaries(st.just('ros__parameters'), st.one_of(
            st.dictionaries(st.sampled_from(NAMES + ['use_sim_time']), VALUE,
                            max_size=4).map(nest),
            st.dictionaries(st.one_of(KEY, st.sampled_from(NAMES)), VALUE, max_size=3),
            VALUE)),
        VALUE), max_size=3))


@settings(FUZZ, max_examples=100)
@given(DOCUMENT)
def test_a_params_file_of_random_structure_loads_or_raises_param_error(document):
    flat = assert_param_error(lambda: load_text(yaml.safe_dump(document).encode()))
    if flat is None:
        return
    assert all(schema.check_value(k, v) == v for k, v in flat.items())
    params = assert_param_error(lambda: schema.resolve(flat))
    if params is not None:
        assert_usable(params)


def render(value, how):
    """Write a value the way a user might type it after --set name=."""
    if how == 'repr':
        return repr(value)
    if how == 'yaml':
        return yaml.safe_dump(value, default_flow_style=True).replace('\n...\n', '').strip()
    return str(value)


@FUZZ
@given(st.one_of(st.sampled_from(NAMES), KEY), st.one_of(VALUE, st.sampled_from(NAMES).flatmap(
    typed_value)), st.sampled_from(['repr', 'yaml', 'str']), st.sampled_from(['=', ' = ', '']))
def test_an_assignment_parses_to_a_checked_value_that_resolves(name, value, how, sep):
    parsed = assert_param_error(lambda: schema.parse_assignment(name + sep + render(value, how)))
    if parsed is None:
        return
    name, value = parsed
    assert schema.check_value(name, value) == value
    # the value survives a params file, and resolves into a stroke and a friction
    text = yaml.safe_dump({'/**': {'ros__parameters': nest({name: value})}})
    assert load_text(text.encode()) == {name: value}
    params = assert_param_error(lambda: schema.resolve({name: value}))
    if params is not None:
        assert params[name] == value
        assert_usable(params)


@settings(FUZZ, max_examples=100)
@given(st.lists(OVERRIDE, max_size=8).map(dict))
def test_resolved_overrides_build_a_usable_stroke_and_friction(overrides):
    params = assert_param_error(lambda: schema.resolve(overrides))
    if params is not None:
        assert all(params[k] == v for k, v in overrides.items())
        assert_usable(params)


@pytest.mark.parametrize('name', NAMES)
def test_the_default_of_every_parameter_passes_the_fuzzed_paths(name):
    # the fuzzers above accept or reject: a parser that rejected everything would pass them
    value = schema.DEFAULTS[name]
    assert schema.parse_assignment(name + '=' + render(value, 'yaml')) == (name, value)
    text = yaml.safe_dump({'/**': {'ros__parameters': nest({name: value})}})
    assert load_text(text.encode()) == {name: value}
    params = schema.resolve({name: value})
    assert params[name] == value
    assert_usable(params)


TAGGED = b'/**: {ros__parameters: {gait: {period: !!%s x}}}'


@pytest.mark.filterwarnings('ignore::RuntimeWarning')  # numpy on the absurd inputs
@pytest.mark.parametrize('call, words', [
    pytest.param(lambda: load_text(b'\xff'), 'not UTF-8', id='file-not-utf8'),
    pytest.param(lambda: load_text(TAGGED % b'float'), 'YAML cannot build',
                 id='file-tag-float'),
    pytest.param(lambda: load_text(TAGGED % b'bool'), 'YAML cannot build', id='file-tag-bool'),
    pytest.param(lambda: load_text(TAGGED % b'timestamp'), 'YAML cannot build',
                 id='file-tag-timestamp'),
    pytest.param(lambda: load_text(b'[' * 1000), 'nested too deeply', id='file-deep'),
    pytest.param(lambda: load_text(b'"a\\nb": {ros__parameters: 1}'), 'not a mapping',
                 id='file-newline-key'),
    pytest.param(lambda: schema.parse_assignment('gait.period=!!float x'), 'gait.period',
                 id='set-tag'),
    pytest.param(lambda: schema.parse_assignment('gait.period=1' + '0' * 400), 'gait.period',
                 id='set-big-int'),
    pytest.param(lambda: schema.parse_assignment('gait.vertices=[1' + '0' * 400 + ', 1.0]'),
                 'gait.vertices', id='set-big-int-list'),
    pytest.param(lambda: schema.parse_assignment('gait.period=' + '[' * 1000), 'gait.period',
                 id='set-deep'),
    pytest.param(lambda: assert_usable(schema.resolve({'body.length': 1e308,
                                                       'gait.amplitude': 1e308})),
                 'breathing stroke', id='resolve-overflow'),
    pytest.param(lambda: assert_usable(schema.resolve({'gait.type': 'square_wave',
                                                       'gait.wave_speed': 5e-324})),
                 'period inf', id='resolve-infinite-period'),
])
def test_params_errors_found_by_fuzzing_are_param_errors(call, words):
    assert words in assert_rejected(call)


# ----------------------------------------------------------------------------------------
# 4. Setpoints: check_setpoint and the simulator's handler
# ----------------------------------------------------------------------------------------

SEGMENTS = 3


def reference_step(start, end, duration, friction):
    """Apply the simulator's rule: an interval whose rates, step or velocity overflow is NaN."""
    with np.errstate(all='ignore'):
        rates = (np.asarray(end) - np.asarray(start)) / duration
        if not np.all(np.isfinite(rates)):
            return math.nan
        try:
            step = integrate_interval(start, end, duration, friction)
            velocity = solve_velocity(end, rates, friction)
        except (ArithmeticError, ValueError):
            return math.nan
    return step if math.isfinite(step) and math.isfinite(velocity) else math.nan


DROPS = ('size', 'names', 'nonfinite', 'nonpositive', 'out_of_order')
# lengths near 1e308 overflow the forces: such a setpoint is dropped (see
# test_a_setpoint_of_overflowing_lengths_is_dropped)
ODD_LENGTH = st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, -1.0, 5e-324, 1e100,
                              -1e100, 1e308])
POSITION = st.one_of(st.floats(1e-3, 10.0), st.floats(-1e100, 1e100), ODD_LENGTH)
NAME_LISTS = st.one_of(st.just([]), st.integers(0, 5).map(
    lambda n: [f'segment_{i}' for i in range(n)]), st.lists(st.text(max_size=10), max_size=5))


def joint_state(stamp_ns, lengths, names=None, nanosec_carry=0):
    """Build a setpoint; nanosec_carry moves whole seconds into a non-canonical nanosec."""
    msg = JointState()
    sec, nanosec = divmod(stamp_ns, NS)
    carry = min(nanosec_carry, sec)
    msg.header.stamp = StampMsg(sec=sec - carry, nanosec=nanosec + carry * NS)
    msg.name = [f'segment_{i}' for i in range(len(lengths))] if names is None else names
    msg.position = [float(v) for v in lengths]
    return msg


@FUZZ
@given(st.integers(1, 6), NAME_LISTS, st.lists(POSITION, max_size=7))
def test_check_setpoint_returns_lengths_or_a_reason(segments, names, position):
    msg = joint_state(0, position, names)
    lengths, kind, reason = check_setpoint(msg, segments)
    valid = (len(position) == segments and names in ([], [f'segment_{i}' for i in range(
        segments)]) and all(math.isfinite(v) and v > 0.0 for v in position))
    if valid:
        assert kind is None and reason is None
        assert lengths.shape == (segments,) and np.all(np.isfinite(lengths))
        assert np.all(lengths > 0.0) and lengths.tolist() == position
    else:
        assert lengths is None and kind in DROPS[:4], kind
        assert isinstance(reason, str) and reason


@pytest.fixture(scope='module')
def simulator():
    # a private context: DDS stays in the run's domain on loopback (conftest.py)
    context = rclpy.context.Context()
    rclpy.init(context=context)
    node = Simulator(context=context, parameter_overrides=[
        Parameter('body.segments', value=SEGMENTS)])
    yield node
    node.destroy_node()
    rclpy.try_shutdown(context=context)


def use_law(node, friction):
    """Set the simulator's friction through its parameters, as a user would."""
    result = node.set_parameters_atomically([
        Parameter(f'friction.{k}', value=v) for k, v in friction.as_dict().items()])
    assert result.successful and node.friction == friction, result.reason


def restart(node, friction):
    """
    Set the law as a user would, then reset the body through the reset service's handler.

    Returns the counts so far.
    """
    use_law(node, friction)
    response = node._on_reset(Trigger.Request(), Trigger.Response())
    assert response.success
    return dict(node.counts)


def counted(node, before):
    """Return the counts since `before`."""
    return {k: node.counts[k] - before[k] for k in node.counts}


@st.composite
def setpoint_streams(draw):
    """Draw a stream of setpoints: mostly valid, with every kind of malformed one."""
    messages = []
    stamp = draw(st.integers(0, 10 * NS))
    lengths = [1.0] * SEGMENTS
    for _ in range(draw(st.integers(1, 30))):
        step = draw(st.one_of(st.integers(1, NS), st.integers(1, 1000), st.just(0),
                              st.integers(-NS, -1), st.integers(0, 2 ** 62)))
        stamp = min(max(stamp + step, 0), (2 ** 31 - 1) * NS)
        kind = draw(st.sampled_from(['valid'] * 4 + ['random', 'size', 'odd', 'names']))
        if kind == 'valid':
            strain = draw(st.lists(st.floats(-3.0, 3.0), min_size=SEGMENTS, max_size=SEGMENTS))
            lengths = [v * math.exp(s) for v, s in zip(lengths, strain)]
            position, names = lengths, None
        elif kind == 'random':
            position = draw(st.lists(POSITION, min_size=SEGMENTS, max_size=SEGMENTS))
            names = draw(NAME_LISTS)
        elif kind == 'size':
            position, names = draw(st.lists(POSITION, max_size=6)), []
        elif kind == 'odd':
            position = list(lengths)
            position[draw(st.integers(0, SEGMENTS - 1))] = draw(ODD_LENGTH)
            names = None
        else:
            position, names = lengths, draw(st.lists(st.text(max_size=10), max_size=5))
        carry = draw(st.sampled_from([0, 0, 0, 1, 4]))
        messages.append(joint_state(stamp, position, names, carry))
    return messages


# absurd lengths (5e-324 after 1e100, 1 ns apart) overflow the rates to inf: numpy warns
@pytest.mark.filterwarnings('ignore::RuntimeWarning')
@settings(FUZZ, max_examples=50)
@given(LAWS, setpoint_streams())
def test_the_simulator_survives_any_setpoint_stream(simulator, friction, messages):
    before = restart(simulator, friction)
    for msg in messages:
        simulator._on_setpoint(msg)
        assert math.isfinite(simulator.x1) and math.isfinite(simulator.velocity)
        counts = counted(simulator, before)
        assert counts['received'] == (counts['integrated'] + counts['duplicates']
                                      + sum(counts[k] for k in DROPS)), counts


@pytest.mark.filterwarnings('ignore::RuntimeWarning')
@settings(FUZZ, max_examples=50)
@given(LAWS, setpoint_streams())
def test_the_simulator_integrates_what_a_reference_model_accepts(simulator, friction, messages):
    before = restart(simulator, friction)
    expected = dict.fromkeys(DROPS + ('integrated', 'duplicates'), 0)
    x1, last, last_stamp = 0.0, None, None
    for msg in messages:
        simulator._on_setpoint(msg)
        # the documented rules, in the handler's order
        stamp = msg.header.stamp.sec * NS + msg.header.stamp.nanosec
        lengths, kind, _ = check_setpoint(msg, SEGMENTS)
        if lengths is None:
            expected[kind] += 1
        elif stamp == last_stamp and np.array_equal(lengths, last):
            expected['duplicates'] += 1
        elif last_stamp is not None and stamp <= last_stamp:
            expected['out_of_order'] += 1
        else:
            step = 0.0 if last is None else reference_step(last, lengths,
                                                           (stamp - last_stamp) / NS, friction)
            if not math.isfinite(step):
                expected['nonfinite'] += 1
                continue
            x1 += step
            last, last_stamp = lengths, stamp
            expected['integrated'] += 1
    counts = counted(simulator, before)
    assert {k: counts[k] for k in expected} == expected
    assert simulator.x1 == x1  # bit for bit: the same steps, summed in the same order


def assert_dropped_as(simulator, before, kind, state):
    """Assert the last setpoint was dropped as `kind`, and the body state is still `state`."""
    counts = counted(simulator, before)
    assert counts[kind] == 1 and sum(counts[k] for k in DROPS) == 1, counts
    assert counts['received'] == counts['integrated'] + 1, counts
    assert (simulator.x1, simulator.stamp_ns, simulator.lengths.tolist()) == state


def test_a_setpoint_with_a_negative_stamp_is_dropped(simulator):
    before = restart(simulator, Friction(1.0, 0.5))
    simulator._on_setpoint(joint_state(NS, [1.0] * SEGMENTS))
    simulator._on_setpoint(joint_state(2 * NS, [1.2] * SEGMENTS))
    state = (simulator.x1, simulator.stamp_ns, simulator.lengths.tolist())
    assert state[0] != 0.0          # the body moved: a drop that moved it again would show
    msg = joint_state(0, [1.0] * SEGMENTS)
    msg.header.stamp.sec = -1
    simulator._on_setpoint(msg)
    assert_dropped_as(simulator, before, 'out_of_order', state)


@pytest.mark.filterwarnings('ignore::RuntimeWarning')  # numpy on the absurd inputs
def test_a_setpoint_of_overflowing_lengths_is_dropped(simulator):
    before = restart(simulator, Friction(1.0, 0.5))
    simulator._on_setpoint(joint_state(0, [1.0] * SEGMENTS))
    simulator._on_setpoint(joint_state(NS, [1.0, 1.3, 1.0]))
    state = (simulator.x1, simulator.stamp_ns, simulator.lengths.tolist())
    assert state[0] != 0.0
    simulator._on_setpoint(joint_state(2 * NS, [1.0, 1e308, 1e308]))
    assert_dropped_as(simulator, before, 'nonfinite', state)
    assert math.isfinite(simulator.velocity)
