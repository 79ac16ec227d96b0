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
`crawler design` against optima computed without it (docs/design.md derives them).

The references never go through the designer: the paper's closed forms (Table 1 as
printed, (3.26)) maximised with scipy, and the kernel on strokes built by hand. Designs
reach them to 1e-3 relative; the designed params file reproduces its prediction in
`crawler simulate` to 1e-12. What is exact (the kernel on a loop's legs, rate independence,
the dissipation over the schedule) is held to 1e-12 relative with abs=0.
"""

import json
import math
import os

from crawler_ros import cli
from crawler_ros.core import params as schema
from crawler_ros.core import theory
from crawler_ros.core.batch import step
from crawler_ros.core.friction import Friction
from crawler_ros.core.schedule import batch_cycle_displacements, Schedule
from crawler_ros.core.strokes import Loop
from crawler_ros.design import Body, design, LawSet, Limits
import numpy as np
import pytest
from scipy import optimize

# A design is a search result, not a closed form: CMA-ES in a bounded cube stops at its
# tolerances, and the families floor the amplitude (1 % of the box) and the speed fraction
# (1e-3), so the optimum is promised to 1e-3 relative (docs/design.md), and tested there.
RELATIVE = 1e-3
# exact results: rounding only (docs/testing.md, 'Exact means 1e-12')
EXACT = 1e-12


def loop_params(vertices, durations, segments):
    return {'gait.type': 'loop', 'body.segments': segments,
            'gait.vertices': [float(v) for shape in vertices for v in shape],
            'gait.leg_durations': [float(d) for d in durations],
            'gait.period': float(sum(durations))}


# ----------------------------------------------------------------------------------------
# The loop, a gait type like the others
# ----------------------------------------------------------------------------------------


def test_a_loop_is_integrated_exactly_on_its_legs():
    vertices = [(0.5, 0.4, 0.6), (0.7, 0.4, 0.5), (0.6, 0.6, 0.4)]
    params = schema.resolve(loop_params(vertices, (0.2, 0.45, 0.35), 3))
    stroke = schema.build_stroke(params)
    assert stroke.describe()['durations'] == [0.2, 0.45, 0.35]
    assert stroke.describe()['kinks'] == [0.0, 0.2, 0.65]
    law = Friction(2.0, 1.0, 0.5, 1.5)
    start, end, durations = stroke.legs()
    by_legs = step(start, end, durations, law.law).sum()
    # crawler simulate's path: setpoints at 200/s and the kinks, linear between
    simulated = batch_cycle_displacements([stroke], law, 200.0)[0]
    assert by_legs == pytest.approx(simulated, rel=EXACT, abs=0.0)    # measured 9e-16


def test_a_loop_through_set_and_simulate(capsys):
    sets = ['gait.type=loop', 'body.segments=2', 'gait.vertices=[0.5, 0.5, 0.6, 0.5, 0.6, 0.6]',
            'gait.leg_durations=[0.2, 0.3, 0.5]', 'gait.period=1.0']
    argv = ['simulate', '--json', '--cycles', '1'] + [a for s in sets for a in ('--set', s)]
    assert cli.main(argv) == 0
    document = json.loads(capsys.readouterr().out)
    assert document['params']['gait.leg_durations'] == [0.2, 0.3, 0.5]
    assert math.isfinite(document['cycles'][0]['displacement'])


@pytest.mark.parametrize('change, message', [
    ({'gait.leg_durations': [0.2, 0.3, 0.6]}, 'sum to'),
    ({'gait.leg_durations': [0.5, 0.5]}, 'one duration per vertex'),
    ({'gait.leg_durations': [0.5, 0.0, 0.5]}, 'finite and > 0'),
])
def test_a_loop_refuses_inconsistent_durations(change, message):
    params = loop_params([(0.5, 0.5), (0.6, 0.5), (0.6, 0.6)], (0.2, 0.3, 0.5), 2)
    params.update(change)
    with pytest.raises(schema.ParamError, match=message):
        schema.resolve(params)


# ----------------------------------------------------------------------------------------
# Dry and Newtonian laws are rate independent (section 3.1)
# ----------------------------------------------------------------------------------------


@pytest.mark.parametrize('law', [Friction(3.0, 1.0), Friction(0.0, 0.0, 4.0, 1.0),
                                 Friction(1.0, 2.5), Friction(0.0, 0.0, 0.5, 2.0)])
def test_the_displacement_of_a_path_does_not_depend_on_its_timing(law):
    rng = np.random.default_rng(7)
    for segments in (1, 2, 4):
        vertices = rng.uniform(0.2, 0.6, (5, segments))
        one = Loop(vertices, rng.uniform(0.1, 1.0, 5))
        other = Loop(vertices, rng.uniform(0.01, 3.0, 5))
        moved = [step(*s.legs(), law.law).sum() for s in (one, other)]
        # (3.14), (3.16) hold at any rate: exact (measured 1.3e-15; |moved| >= 0.09 m)
        assert moved[0] == pytest.approx(moved[1], rel=EXACT, abs=0.0)


def speed_design(law, rate, segments=1, family='loop', low=0.5, high=1.5):
    return design(Body(segments, 1.0), LawSet(law), Limits(low, high, rate), 'speed', family,
                  baseline=False)


@pytest.mark.parametrize('law, expected', [
    # (3.14): one segment, dry: (2 alpha - 1) R / 2 at r_e = r_c = R
    (Friction(3.0, 1.0), (2 * 0.75 - 1.0) / 2.0),
    # (3.16): Newtonian: (beta - 1)/(beta + 1) R / 2, beta = sqrt(mu_-/mu_+) = 2
    (Friction(0.0, 0.0, 4.0, 1.0), (2.0 - 1.0) / (2.0 + 1.0) / 2.0),
])
def test_rate_independent_speed_optimum_is_at_max_rate_and_scales_with_it(law, expected):
    rate = 0.4
    found = speed_design(law, rate)
    assert found.value == pytest.approx(expected * rate, rel=RELATIVE)
    twice = speed_design(law, 2.0 * rate)
    assert twice.value / found.value == pytest.approx(2.0, rel=RELATIVE)
    start, end, durations = found.stroke.legs()
    assert np.abs(end - start).max(axis=1) / durations == pytest.approx(
        [rate, rate], rel=RELATIVE)


# ----------------------------------------------------------------------------------------
# A one-segment Bingham crawler: speed = (a_c(r_c) - a_e(r_e)) / (1/r_e + 1/r_c)
# ----------------------------------------------------------------------------------------


def backslide(rate, law):
    """a_e(r) = -x1dot/r on extension at rate r, from Table 1 as printed."""
    return -theory.table1_printed(rate, law) / rate


def advance(rate, law):
    """a_c(r) = x1dot/r on contraction at rate r, from Table 1 as printed."""
    return theory.table1_printed(-rate, law) / rate


def best_bingham_speed(law, top):
    """Maximise the speed over (r_e, r_c) in (0, top]^2 with scipy, from several starts."""
    def minus_speed(rates):
        r_e, r_c = rates
        return -(advance(r_c, law) - backslide(r_e, law)) / (1.0 / r_e + 1.0 / r_c)
    starts = [(top, top), (0.5 * top, 0.5 * top), (0.1 * top, top), (top, 0.1 * top),
              (0.01 * top, 0.01 * top)]
    results = [optimize.minimize(minus_speed, s, method='L-BFGS-B',
                                 bounds=[(1e-6 * top, top)] * 2) for s in starts]
    best = min(results, key=lambda r: r.fun)
    return -best.fun, best.x


@pytest.mark.parametrize('law, top, interior', [
    # viscous contrast reversed (mu_- < mu_+): the speed peaks inside, near r = 1.02
    (Friction(3.0, 1.0, 1.0, 4.0), 10.0, True),
    # viscous contrast beyond the dry one: best at the fastest rate
    (Friction(1.0, 1.0, 4.0, 1.0), 1.0, False),
    (Friction(2.0, 1.0, 3.0, 1.0), 2.0, False),
])
def test_one_segment_bingham_speed_optimum(law, top, interior):
    expected, rates = best_bingham_speed(law, top)
    assert (rates.max() < 0.5 * top) == interior
    # a_c = 1 - a_e (docs/design.md): one rate for both halves, to L-BFGS-B's stopping
    # tolerance (an optimum's location: the speed is flat there to second order)
    assert rates[0] == pytest.approx(rates[1], rel=1e-3)
    found = speed_design(law, top, low=0.5, high=1.5)
    assert found.value == pytest.approx(expected, rel=RELATIVE)
    start, end, durations = found.stroke.legs()
    # the value is within RELATIVE, so the rates that give it within about sqrt(RELATIVE)
    assert np.abs(end - start).max(axis=1) / durations == pytest.approx(rates, rel=2e-2)


def test_a_c_plus_a_e_is_one_and_a_e_is_monotone():
    rng = np.random.default_rng(3)
    rates = np.geomspace(1e-3, 1e3, 60)
    eps = np.finfo(float).eps
    for _ in range(50):
        law = Friction(*rng.uniform(0.0, 3.0, 4))
        tm, tp, mm, mp = law.law
        a_e = np.array([backslide(r, law) for r in rates])
        a_c = np.array([advance(r, law) for r in rates])
        # Lemma 1 is exact; Table 1 as printed subtracts two numbers near (tau_- + tau_+)/r
        # and divides by mu_- - mu_+: a rounding error of eps (tau_- + tau_+)/(r |mu_- - mu_+|)
        # in a (2e-11 at r = 1e-3 on these laws); measured at most 5.9 times it
        cancellation = (tm + tp) / (rates * abs(mm - mp))
        assert (np.abs(a_e + a_c - 1.0) <= 16.0 * eps * (1.0 + cancellation)).all()
        steps = np.diff(a_e)
        # monotone, but for rounding steps of the same size
        slack = 16.0 * eps * (1.0 + cancellation[1:])
        assert (steps >= -slack).all() or (steps <= slack).all()


def displacement_design(law, rate, max_period=60.0):
    return design(Body(1, 1.0), LawSet(law), Limits(0.5, 1.5, rate, max_period=max_period),
                  'displacement', 'loop', baseline=False)


def test_one_segment_displacement_per_travel_at_max_rate():
    # tau_-/tau_+ = 1 < beta = 2: a_e falls with the rate, best at R: (1 - 2 a_e(R)) / 2
    law, rate = Friction(1.0, 1.0, 4.0, 1.0), 0.8
    found = displacement_design(law, rate)
    assert found.value == pytest.approx(0.5 - backslide(rate, law), rel=RELATIVE)
    assert not found.notes


def test_one_segment_displacement_supremum_at_zero_rate_is_not_reached():
    # tau_-/tau_+ = 3 > beta = 1: a_e grows with the rate; the supremum (2 alpha - 1)/2
    # is the dry limit at zero rate: the design sits at the slowest it may and says so
    law, rate = Friction(3.0, 1.0, 1.0, 1.0), 1.0
    supremum = (2.0 * 0.75 - 1.0) / 2.0
    found = displacement_design(law, rate)
    start, end, durations = found.stroke.legs()
    slowest = float((np.abs(end - start).max(axis=1) / durations).max())
    assert found.value < supremum
    assert found.value == pytest.approx(0.5 - backslide(slowest, law), rel=RELATIVE)
    assert found.value > 0.99 * supremum
    assert any('supremum' in note for note in found.notes)


@pytest.mark.parametrize('law', [Friction(3.0, 1.0, 1.0, 0.5), Friction(1.0, 2.0, 3.0, 1.0),
                                 Friction(0.0, 0.0, 4.0, 1.0), Friction(3.0, 1.0)])
def test_one_segment_dissipation_closed_form(law):
    # D = delta (l_0 + delta/2)(psi(r_e) + psi(r_c)), psi from a_e (docs/design.md)
    from crawler_ros.core import metrics
    tm, tp, mm, mp = law.law
    l_0, l_1, r_e, r_c = 0.6, 0.9, 0.3, 0.7

    def psi(rate):
        a = backslide(rate, law)
        return (tm * a * a + tp * (1 - a) ** 2) / 2 + rate * (mm * a ** 3 + mp * (1 - a) ** 3) / 3
    stroke = Loop([[l_0], [l_1]], [(l_1 - l_0) / r_e, (l_1 - l_0) / r_c])
    found = metrics.evaluate([stroke], law, 200.0)
    # over the schedule's own intervals (whole ns): each at its rate r_k, (l_b^2 - l_a^2)/2
    # psi(r_k) [J]; exact (measured 2e-16)
    start, end, durations = Schedule.of(stroke, 200.0).intervals
    start, end = start[:, 0], end[:, 0]
    over_schedule = math.fsum(abs(b * b - a * a) / 2 * psi(abs(b - a) / t)
                              for a, b, t in zip(start, end, durations) if b != a)
    assert found.dissipation[0] == pytest.approx(over_schedule, rel=EXACT, abs=0.0)
    # the continuous-time legs: the leg of 0.3/0.7 s ends on a rounded ns, which moves
    # the Bingham rates (the dry law is rate independent: exact); measured 7e-10
    expected = (l_1 * l_1 - l_0 * l_0) / 2 * (psi(r_e) + psi(r_c))
    assert found.dissipation[0] == pytest.approx(expected, rel=1e-8, abs=0.0)


def test_one_segment_efficiency_supremum_at_zero_amplitude_is_not_reached():
    # dry (3, 1): a_e = 1 - alpha = 1/4, psi = (tau_- a^2 + tau_+ (1 - a)^2) / 2 = 3/8;
    # a cycle between l_0 and l_0 + delta: (1 - 2 a) / ((l_0 + delta/2) 2 psi) [m/J]
    law, low, high = Friction(3.0, 1.0), 0.5, 1.5
    floor = 0.01 * (high - low)

    def efficiency(l_0, delta):
        return 0.5 / ((l_0 + 0.5 * delta) * 0.75)
    found = design(Body(1, 1.0), LawSet(law), Limits(low, high, 0.5), 'efficiency', 'loop',
                   baseline=False)
    assert found.value == pytest.approx(efficiency(low, floor), rel=RELATIVE)
    assert found.value < efficiency(low, 0.0)
    assert found.predicted['efficiency'] == pytest.approx(found.value, rel=EXACT, abs=0.0)
    assert any('zero amplitude' in note for note in found.notes)


# ----------------------------------------------------------------------------------------
# Section 3.3: the composite stride
# ----------------------------------------------------------------------------------------


def stride_period(delta, lam, h, rate):
    """Return the period of A-B-C-D at one Euclidean speed, its fastest segment at rate."""
    a, b = np.array([lam + delta, lam]), np.array([lam, lam + delta])
    points = np.array([a, b, h * b, h * a])
    steps = np.roll(points, -1, axis=0) - points
    norms = np.linalg.norm(steps, axis=1)
    return float(np.max(np.abs(steps).max(axis=1) / norms) * norms.sum() / rate)


def test_composite_stride_speed_against_3_26():
    alpha, rate, low, high = 0.75, 0.5, 0.3, 0.7
    # the designer's floor: delta and h - 1 at least 1 % (of the box, of 1); the supremum
    # is at delta -> 0, where the stride becomes a two-segment breather: (2 alpha - 1) R
    floor = 0.01 * (high - low)

    def minus_speed(x):
        lam, delta, h = x
        if delta < floor or h < 1.01 or h * (lam + delta) > high:
            return 1.0
        return -theory.eq_3_26(delta, lam, h, alpha) / stride_period(delta, lam, h, rate)
    result = optimize.differential_evolution(
        minus_speed, [(low, high), (floor, high - low), (1.01, high / low)], seed=1,
        tol=1e-12, maxiter=3000, polish=False)
    result = optimize.minimize(minus_speed, result.x, method='Nelder-Mead',
                               options={'xatol': 1e-12, 'fatol': 1e-15, 'maxiter': 20000})
    assert -result.fun < (2 * alpha - 1) * rate
    found = design(Body(2, 1.0), LawSet(Friction(3.0, 1.0)), Limits(low, high, rate),
                   'speed', 'composite_stride', baseline=False)
    assert found.families['composite_stride']['value'] == pytest.approx(-result.fun,
                                                                        rel=RELATIVE)


def test_no_composite_stride_moves_forward_at_alpha_one_half():
    # (3.26) at alpha = 1/2 is delta (1 - h)/2 < 0: every stride moves against +x
    found = design(Body(2, 1.0), LawSet(Friction(1.0, 1.0)), Limits(0.3, 0.7, 0.5),
                   'speed', 'composite_stride', baseline=False)
    assert found.families['composite_stride']['value'] < 0.0


# ----------------------------------------------------------------------------------------
# The command: its params file, its JSON, bad input
# ----------------------------------------------------------------------------------------


PARAMS = """/**:
  ros__parameters:
    body: {length: 1.0, segments: %d}
    friction: {tau_minus: 3.0, tau_plus: 1.0, mu_minus: 1.0, mu_plus: 0.5}
    commands: {min_length: %r, max_length: %r, max_rate: 0.5}
"""


def write_params(tmp_path, segments=2, low=0.3, high=0.7):
    path = tmp_path / 'robot.yaml'
    path.write_text(PARAMS % (segments, low, high))
    return path


@pytest.mark.parametrize('family', ['loop', 'breathing'])
def test_the_designed_yaml_reproduces_its_speed_in_simulate(tmp_path, capsys, family):
    params = write_params(tmp_path)
    out = tmp_path / 'design.yaml'
    assert cli.main(['design', '--params', str(params), '--objective', 'speed', '--family',
                     family, '--out', str(out), '--json']) == 0
    document = json.loads(capsys.readouterr().out)
    assert set(document) == {'objective', 'value', 'law', 'limits', 'stroke', 'predicted',
                             'margins', 'baseline', 'evaluations', 'seconds'}
    assert set(document['predicted']) == {'displacement_per_cycle', 'period', 'speed',
                                          'efficiency', 'peak_force'}
    assert all(slack >= 0.0 for slack in document['margins'].values())
    assert (tmp_path / 'design.png').stat().st_size > 0
    assert cli.main(['simulate', '--params', str(out), '--cycles', '2', '--json']) == 0
    simulated = json.loads(capsys.readouterr().out)
    for row in simulated['cycles']:
        speed = row['displacement'] / (row['t_end'] - row['t_start'])
        # the same kernel on the same schedule (measured 6e-16)
        assert speed == pytest.approx(document['predicted']['speed'], rel=EXACT, abs=0.0)


def test_robust_design_reports_its_spread(tmp_path, capsys):
    law = tmp_path / 'law.json'
    law.write_text(json.dumps({'model': 'dry', 'cycles': 10, 'law': {
        'tau_minus': {'value': 0.75, 'low': 0.7, 'high': 0.8},
        'tau_plus': {'value': 0.25, 'low': 0.2, 'high': 0.3}}}))
    assert cli.main(['design', '--params', str(write_params(tmp_path, 1, 0.5, 1.5)),
                     '--law', str(law), '--robust', '--objective', 'speed', '--family',
                     'loop', '--json']) == 0
    document = json.loads(capsys.readouterr().out)
    spread = document['law']['robust']
    assert spread['min'] <= spread['low_quantile'] <= spread['median'] <= spread['max']
    # dry, one segment: (2 alpha - 1) R / 2 on each law; the 10 % quantile of alpha in
    # [0.7, 0.8] is near 0.71, below the nominal 0.75
    assert 0.5 * (2 * 0.7 - 1) * 0.5 < document['value'] < 0.5 * (2 * 0.75 - 1) * 0.5


BAD_LAWS = {
    'not json': 'this is not json',
    'no law': json.dumps({'model': 'dry', 'cycles': 3}),
    'bad model': json.dumps({'model': 'wet', 'cycles': 3, 'law': {}}),
    'no numbers': json.dumps({'model': 'dry', 'cycles': 3,
                              'law': {'tau_minus': {'value': 'x', 'low': 0, 'high': 1}}}),
}


@pytest.mark.parametrize('case', [
    ['--objective', 'fastest'],
    ['--objective', 'speed', '--family', 'hopping'],
    ['--objective', 'speed', '--set', 'friction.tau_plus=0.0', '--set',
     'friction.mu_plus=0.0'],
    ['--objective', 'speed', '--set', 'commands.min_length=0.8'],
    ['--objective', 'speed', '--set', 'commands.max_rate=0.0'],
    ['--objective', 'speed', '--law', 'LAW:not json'],
    ['--objective', 'speed', '--law', 'LAW:no law'],
    ['--objective', 'speed', '--law', 'LAW:bad model'],
    ['--objective', 'speed', '--law', 'LAW:no numbers'],
], ids=['objective', 'family', 'one-sided law', 'min >= max', 'max_rate 0', 'not json',
        'no law', 'bad model', 'no numbers'])
def test_bad_input_exits_2_and_writes_nothing(tmp_path, capsys, case):
    argv = ['design', '--params', str(write_params(tmp_path)), '--out',
            str(tmp_path / 'out.yaml')]
    for arg in case:
        if arg.startswith('LAW:'):
            path = tmp_path / 'law.json'
            path.write_text(BAD_LAWS[arg[4:]])
            arg = str(path)
        argv.append(arg)
    try:
        code = cli.main(argv)
    except SystemExit as error:    # argparse
        code = error.code
    assert code == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and 'error' in error[0]
    assert not (tmp_path / 'out.yaml').exists() and not (tmp_path / 'out.png').exists()


# ----------------------------------------------------------------------------------------
# Never worse than the paper's families
# ----------------------------------------------------------------------------------------


def grid_of_paper_families(body, law, limits, points=5):
    """Return the best speed of the paper's families on a grid of their cubes (no search)."""
    from crawler_ros.core import hardware
    from crawler_ros.design import families as fam
    import itertools
    best = -math.inf
    check = {'commands.min_length': limits.low, 'commands.max_length': limits.high,
             'commands.max_rate': limits.max_rate}
    for name in fam.PAPER:
        family = fam.REGISTRY[name]
        if family.applies(body, limits):
            continue
        axis = np.linspace(0.0, 1.0, points)
        for z in itertools.product(axis, repeat=family.dimension(body)):
            try:
                stroke = family.stroke(np.array(z), body, limits)
            except ValueError:
                continue
            if stroke is None:
                continue
            schedule = Schedule.of(stroke, body.setpoint_rate)
            try:
                hardware.check_limits(schedule, check)
            except schema.ParamError:
                continue
            moved = batch_cycle_displacements([stroke], law, body.setpoint_rate)[0]
            best = max(best, moved / (schedule.period_ns * 1e-9))
    return best


# make test takes the first CASES; `make design-check` all 20 (docs/design.md has their table)
CASES = int(os.environ.get('CRAWLER_DESIGN_CASES', '2'))


@pytest.mark.parametrize('seed', range(CASES))
def test_a_design_is_never_worse_than_the_papers_families(seed):
    from crawler_ros.design.cases import random_case
    body, law, limits = random_case(seed)
    found = design(body, LawSet(law), limits, 'speed', seed=seed, restarts=1)
    assert found.value >= found.baseline['value']
    # to 1e-4 of max_rate: where no stroke moves forward, the best stands (almost) still
    grid = grid_of_paper_families(body, law, limits)
    assert found.value >= grid - max(1e-9 * abs(grid), 1e-4 * limits.max_rate)
