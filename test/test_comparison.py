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

"""Model comparison (core only): what one breather, two rates and two segments can tell."""

import math

from crawler_ros.core import params as schema
from crawler_ros.core import strokes
from crawler_ros.core.comparison import chi2_95, compare, f_95, identified_law
from crawler_ros.core.contract import Coefficient, IdentifiedLaw
from crawler_ros.core.experiment import simulated_runs
from crawler_ros.core.friction import Friction
from crawler_ros.core.identify import Predictor, stroke_key
from crawler_ros.core.schedule import batch_cycle_displacements
from crawler_ros.core.sensor import SensorModel
import numpy as np
import pytest

DRY = Friction(3.0, 1.0)  # alpha = 3/4
BINGHAM = Friction(3.0, 1.0, 6.0, 2.0)
# exact results: rounding only (docs/testing.md, 'Exact means 1e-12')
EXACT = 1e-12


def emulated(law, strokes_params, cycles=3, seed=0):
    """Cycles the estimator closes on the emulator's sensor model (87 Hz +-30 %, noise)."""
    return simulated_runs(law, strokes_params, SensorModel(), cycles, seed)


def exact(law, strokes_params, cycles=3):
    """Noiseless cycles (the simulator's odometry on its grid): no uncertainty stated."""
    predictor, found = Predictor(), []
    for stroke in strokes_params:
        params = dict(schema.DEFAULTS, **stroke)
        predictor.stroke(params)
        value = predictor.displacements([stroke_key(params)], law)[0]
        found += [{'params': params, 'measured': value, 'uncertainty': -1.0}] * cycles
    return found


def test_the_quantiles_are_the_tables():
    # chi2 and F tables (Abramowitz & Stegun 26.4, 26.6), not the code's closed forms
    assert chi2_95(1) == pytest.approx(3.841, abs=1e-3)
    assert chi2_95(2) == pytest.approx(5.991, abs=1e-3)
    assert f_95(1, 10) == pytest.approx(4.96, abs=0.01)
    assert f_95(2, 6) == pytest.approx(5.14, abs=0.01)
    assert f_95(2, 30) == pytest.approx(3.32, abs=0.01)
    assert f_95(1, 0) == math.inf


def test_one_breather_dry_and_newtonian_fit_equally_and_no_stroke_tells_them_apart():
    cycles, odometry = emulated(DRY, [{'gait.amplitude': 0.1}])
    law = identified_law(cycles, configured=DRY, odometry=odometry)
    comparison = law.comparison
    print(comparison.verdict)
    assert comparison.equal == ('dry', 'newtonian') and comparison.preferred is None
    assert comparison.verdict.startswith('dry and newtonian fit equally (within the noise')
    assert '\n' not in comparison.verdict
    scores = {s.model: s for s in comparison.models}
    # (3.15) = (3.17): the two fits have the same residuals (measured 1.8e-16)
    assert scores['dry'].chi2 == pytest.approx(scores['newtonian'].chi2, rel=EXACT, abs=0.0)
    assert not scores['bingham'].admitted and 'one rate' in scores['bingham'].reason
    assert not comparison.separation.possible
    assert 'no stroke can' in comparison.separation.reason
    assert law.model == 'dry'  # the configured kind, of the two that fit equally
    assert IdentifiedLaw.from_json(law.to_json()) == law


def test_a_breather_at_two_rates_on_a_bingham_law_prefers_bingham_with_the_evidence():
    cycles, _ = emulated(BINGHAM, [{'gait.period': 0.5}, {'gait.period': 2.0}])
    comparison, scores = compare(cycles)
    print(comparison.verdict)
    assert comparison.preferred == 'bingham' and comparison.equal == ()
    against = {t.model: t for t in comparison.tests}
    assert set(against) == {'dry', 'newtonian'}
    for test in against.values():
        assert test.against == 'bingham' and test.significant
        assert test.value > test.threshold
        # two strokes fix two of bingham's coefficients: one added degree of freedom
        assert test.dof[0] == 1
        expected = chi2_95(1) if test.statistic == 'chi2' else f_95(1, test.dof[1])
        assert test.threshold == expected
        assert f'{test.threshold:.3g}' in comparison.verdict
    bingham = {s.model: s for s in comparison.models}['bingham']
    assert bingham.admitted and bingham.coefficients == 2 and not bingham.identified


def test_a_dry_law_at_two_rates_keeps_bingham_out():
    cycles, _ = emulated(DRY, [{'gait.period': 0.5}, {'gait.period': 2.0}], seed=1)
    comparison, _ = compare(cycles)
    print(comparison.verdict)
    assert comparison.equal == ('dry', 'newtonian')
    assert all(not t.significant for t in comparison.tests)


def test_noiseless_cycles_fit_exactly_and_say_so():
    law = identified_law(exact(DRY, [{'gait.amplitude': 0.1}]), configured=DRY)
    assert law.comparison.noise == 'scatter' and law.comparison.equal == ('dry', 'newtonian')
    coefficient = law.law['tau_minus']
    assert coefficient.exact and coefficient.shown() == '0.75 (exact)'
    assert 'tau_minus 0.75 (exact)' in law.message()
    assert Coefficient(0.75, 0.7, 0.8).shown() == '0.75 [0.7, 0.8]'


def test_one_segment_strokes_never_tell_dry_from_newtonian():
    """Any l(t) of one segment: (3.14) and (3.16) agree for alpha = beta / (beta + 1)."""
    rng = np.random.default_rng(4)
    for alpha in (0.6, 0.75, 0.9):
        beta = alpha / (1.0 - alpha)
        newtonian = Friction(0.0, 0.0, beta * beta, 1.0)
        for _ in range(3):
            polygon = strokes.Polygon([[v] for v in rng.uniform(0.8, 1.2, 5)], 1.0)
            dry, viscous = batch_cycle_displacements([polygon] * 2,
                                                     [Friction(alpha, 1.0 - alpha), newtonian],
                                                     200.0)
            assert dry == pytest.approx(viscous, rel=EXACT, abs=0.0)   # |dry| >= 0.044 m


def test_one_segment_alone_moved_on_two_segments_is_the_hand_derived_closed_form():
    """docs/real-robot.md: l1 from L/2 to L/2 + delta and back, l2 = L/2 held, dry alpha."""
    alpha, delta, half = 0.75, 0.1, 0.5
    # elongation: rest point (1 - alpha) l inside segment 1, x1-dot = -(1 - alpha) l / l1 l1-dot;
    # contraction: segment 2 sticks (tau_+ l1 <= tau_- l2), x1-dot = -l1-dot
    expected = delta - (1.0 - alpha) * (delta + half * math.log((half + delta) / half))
    polygon = strokes.Polygon([[half, half], [half + delta, half]], 1.0)
    simulated = batch_cycle_displacements([polygon], [Friction(alpha, 1.0 - alpha)], 2000.0)
    assert simulated[0] == pytest.approx(expected, rel=EXACT, abs=0.0)   # measured 3e-16


def test_two_segments_name_the_stroke_that_tells_dry_from_newtonian():
    two = {'body.segments': 2, 'gait.type': 'constant_length', 'gait.amplitude': 0.1}
    cycles, odometry = emulated(DRY, [two])
    law = identified_law(cycles, configured=DRY, odometry=odometry)
    comparison = law.comparison
    assert comparison.equal == ('dry', 'newtonian')  # (3.24): a breather of segment 1
    separation = comparison.separation
    print(separation)
    assert separation.possible and separation.params['gait.type'] == 'polygon'
    assert separation.cycles >= 3
    # the predictions, again from the fitted laws, independently of the design
    tau = law.law['tau_minus'].value
    beta = tau / (1.0 - tau)
    stroke = schema.build_stroke(dict(schema.DEFAULTS, **separation.params))
    dry, viscous = batch_cycle_displacements(
        [stroke] * 2, [Friction(tau, 1.0 - tau), Friction(0.0, 0.0, beta * beta, 1.0)], 200.0)
    # the same kernel on the same stroke (measured 5e-15)
    assert separation.predicted['dry'] == pytest.approx(dry, rel=EXACT, abs=0.0)
    assert separation.predicted['newtonian'] == pytest.approx(viscous, rel=EXACT, abs=0.0)
    # enough cycles to see the difference: 95 % power at the 5 % level
    assert separation.cycles * (dry - viscous) ** 2 >= 12.9 * separation.uncertainty ** 2


def test_a_stroke_that_stretches_the_segments_unequally_picks_dry():
    """The separating stroke's cycles, run on the dry law: Newtonian fits worse."""
    two = {'body.segments': 2, 'gait.type': 'constant_length', 'gait.amplitude': 0.1}
    unequal = {'body.segments': 2, 'gait.type': 'polygon',
               'gait.vertices': [0.5, 0.5, 0.45, 0.69]}
    cycles, _ = emulated(DRY, [two, unequal], seed=2)
    comparison, _ = compare(cycles)
    print(comparison.verdict)
    assert comparison.preferred == 'dry' and comparison.equal == ()
    assert comparison.verdict.startswith('dry preferred: newtonian fits worse (')
