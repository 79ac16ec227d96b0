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
Which law the cycles support: every model the data admit, compared (no ROS).

Dry and Newtonian (one coefficient each) are nested in Bingham: dry at mu = 0, Newtonian
in the limit tau / mu -> 0 (the law counts only up to a factor, section 3.1). A nested
pair is a likelihood-ratio test with the noise the cycles state: the drop in
chi2 = sum ((measured - fitted) / u)^2 against chi2's 95 % quantile, with as many degrees
of freedom as coefficients added. Where the largest model's residuals scatter more than
the stated noise (chi2 / dof > 1), or no cycle states one, the noise is taken from that
scatter and the test is F with (added, residual) degrees of freedom. Dry and Newtonian
are not nested and have one coefficient each: they fit equally when their chi2 differ by
no more than the same 1-degree threshold. Coefficients are counted as the data determine
them (the rank of the weighted Jacobian): Bingham on breathers at two rates has two.
docs/real-robot.md gives the reasons for this choice.
"""

import dataclasses
import math
from typing import Any, Dict, Optional, Sequence, Tuple

import numpy as np

from .contract import Coefficient, Comparison, IdentifiedLaw, ModelScore, ModelTest
from .contract import NextExperiment
from .experiment import next_experiment, separation
from .friction import Friction
from .identify import default_model, fit_of, MODELS, NAMES, normalised, Observation, periods
from .identify import Predictor, Solution, solve, stroke_key, StrokeKey, t975, uncertainties
from .identify import unidentifiable
from .sensor import SeenOdometry

Z975 = 1.959963984540054
SIMPLE = ('dry', 'newtonian')
RANK_TOLERANCE = 1e-6  # singular values of the column-scaled Jacobian below this: not fixed
EXACT = Coefficient.EXACT  # the numerical floor of the noise, relative to the largest cycle


def chi2_95(dof: int) -> float:
    """Return the 95 % quantile of chi2 with 1 or 2 degrees of freedom (closed forms)."""
    if dof == 1:
        return Z975 ** 2
    if dof == 2:
        return -2.0 * math.log(0.05)
    raise ValueError(f'chi2_95: {dof} degrees of freedom (1 or 2 only)')


def f_95(dof: int, residual: int) -> float:
    """Return the 95 % quantile of F(dof, residual), dof 1 (t^2) or 2 (closed form)."""
    if residual <= 0:
        return math.inf
    if dof == 1:
        return t975(residual) ** 2
    if dof == 2:
        return residual / 2.0 * (0.05 ** (-2.0 / residual) - 1.0)
    raise ValueError(f'f_95: {dof} degrees of freedom (1 or 2 only)')


def determined(solution: Solution, keys: Sequence[StrokeKey]) -> int:
    """Return how many coefficients the data fix: the Jacobian's rank, at most the strokes."""
    jac = solution.jacobian
    norms = np.linalg.norm(jac, axis=0)
    if not np.any(norms > 0.0):
        return 0
    singular = np.linalg.svd(jac[:, norms > 0.0] / norms[norms > 0.0], compute_uv=False)
    rank = int(np.sum(singular > RANK_TOLERANCE * singular[0]))
    return min(rank, len(set(keys)))


class Scores:
    """Each admitted model's solution, chi2 and coefficients; the noise they share."""

    def __init__(self, observations, predictor: Predictor):
        self.solutions, self.coefficients, self.scores = {}, {}, {}
        keys = [stroke_key(o['params']) for o in observations]
        n = len(observations)
        u = uncertainties(observations)
        self.stated = bool(np.any(u > 0.0))
        for model in MODELS:
            reason = self._inadmissible(model, keys, n)
            if reason:
                self.scores[model] = ModelScore(model, False, reason=reason)
                continue
            solution = solve(observations, model, predictor)
            count = determined(solution, keys)
            if count >= n or (model == 'bingham' and count <= 1):
                why = (f'{model}: {n} cycle(s) leave no degree of freedom' if count >= n
                       else 'bingham: the strokes fix no more than one coefficient')
                self.scores[model] = ModelScore(model, False, count, reason=why)
                continue
            self.solutions[model], self.coefficients[model] = solution, count
            weighted = solution.residual * np.sqrt(solution.weights)
            chi2 = float(weighted @ weighted) if self.stated else float(
                solution.residual @ solution.residual)
            why = unidentifiable(model, keys, n)
            if not why and count < len(NAMES[model]):
                why = f'{model}: the strokes fix {count} of {len(NAMES[model])} coefficients'
            self.scores[model] = ModelScore(model, True, count, chi2, not why, why)
        self.largest = max(self.solutions, key=lambda m: self.coefficients[m], default=None)
        self.residual_dof = (n - self.coefficients[self.largest]) if self.largest else 0
        self._noise(observations)

    @staticmethod
    def _inadmissible(model, keys, n) -> str:
        if n <= len(NAMES[model]) and model != 'bingham':
            return f'{model}: {n} cycle(s) cannot fit {len(NAMES[model])} coefficient(s)'
        if model == 'bingham' and len(periods(keys)) < 2:
            return ('bingham: strokes at one rate (gait.period) only: a rate-independent '
                    'law fits them as well as it can (tau / mu sets a velocity scale)')
        return ''

    def _noise(self, observations):
        """Set the noise the tests use: stated (scaled up if exceeded), or the scatter's."""
        dof = self.residual_dof
        chi2 = self.scores[self.largest].chi2 if self.largest else 0.0
        if self.stated:
            self.scale = max(1.0, chi2 / dof) if dof > 0 else 1.0
            self.estimated = self.scale > 1.0
        else:
            biggest = max(abs(o['measured']) for o in observations)
            floor = (EXACT * biggest) ** 2  # noiseless data: the fit's rounding
            self.scale = max(chi2 / dof, floor) if dof > 0 else floor
            self.estimated = True

    def test(self, model: str, against: str) -> ModelTest:
        """Compare two admitted models: nested if `against` has more coefficients."""
        added = self.coefficients[against] - self.coefficients[model]
        drop = self.scores[model].chi2 - self.scores[against].chi2
        if added <= 0:  # the same size: they differ by a 1-degree drop
            added, drop = 1, abs(drop)
        if self.estimated:
            value = drop / added / self.scale
            threshold, statistic = f_95(added, self.residual_dof), 'F'
            dof = (added, self.residual_dof)
        else:
            value, threshold, statistic, dof = drop, chi2_95(added), 'chi2', (added,)
        return ModelTest(model, against, statistic, value, threshold, dof,
                         bool(value > threshold))


def compare(observations: Sequence[Observation],
            predictor: Optional[Predictor] = None) -> Tuple[Comparison, 'Scores']:
    """
    Fit every admitted model and compare them (no experiment design yet).

    Args:
        observations: [{'params', 'measured', 'uncertainty'}] as core.identify.fit takes.
        predictor: the stroke cache (shared with later fits).

    Returns:
        (Comparison, Scores): the record, and the solutions behind it.
    """
    scores = Scores(observations, predictor or Predictor())
    admitted = [m for m in MODELS if m in scores.solutions]
    tests, rejected = [], set()
    if 'bingham' in admitted:
        for model in (m for m in SIMPLE if m in admitted):
            tests.append(scores.test(model, 'bingham'))
            if tests[-1].significant:
                rejected.add(model)
    candidates = [m for m in SIMPLE if m in admitted and m not in rejected]
    equal, preferred = (), None
    if len(candidates) == 2:
        pair = scores.test(*candidates)
        tests.append(pair)
        if pair.significant:
            preferred = min(candidates, key=lambda m: scores.scores[m].chi2)
        else:
            equal = tuple(candidates)
    elif candidates:
        preferred = candidates[0]
    elif 'bingham' in admitted:
        preferred = 'bingham'
    comparison = Comparison(
        _verdict(preferred, equal, tests, scores, admitted), preferred, equal,
        'scatter' if not scores.stated else 'stated',
        math.sqrt(scores.scale) if not scores.stated else scores.scale,
        scores.residual_dof, tuple(scores.scores[m] for m in MODELS), tuple(tests))
    return comparison, scores


def _shown(test: ModelTest) -> str:
    dof = ', '.join(str(d) for d in test.dof)
    sign = '>' if test.significant else '<='
    name = 'chi2 drop' if test.statistic == 'chi2' else 'F'
    return f'{name} {test.value:.3g} {sign} {test.threshold:.3g} ({dof} dof, 95 %)'


def _verdict(preferred, equal, tests, scores, admitted) -> str:
    """Return the one line: what the data prefer, or which fit equally, and the evidence."""
    if not admitted:
        return 'too few cycles to compare models: ' + '; '.join(
            s.reason for s in scores.scores.values())
    against = {t.model: t for t in tests if t.against == 'bingham'}
    if equal:
        line = f'{equal[0]} and {equal[1]} fit equally (within the noise: {_shown(tests[-1])})'
        if against:
            line += '; bingham fits no better (' + ', '.join(
                f'against {m}: {_shown(t)}' for m, t in against.items()) + ')'
        return line
    if preferred == 'bingham':
        return 'bingham preferred: ' + ', '.join(
            f'{m} rejected ({_shown(t)})' for m, t in against.items())
    evidence = []
    for pair in (t for t in tests if t.against != 'bingham'):
        worse = pair.against if pair.model == preferred else pair.model
        evidence.append(f'{worse} fits worse ({_shown(pair)})')
    evidence += [f'{m} rejected against bingham ({_shown(t)})' for m, t in against.items()
                 if t.significant]
    if preferred in against:
        evidence.append(f'bingham fits no better ({_shown(against[preferred])})')
    return f'{preferred} preferred' + (': ' + '; '.join(evidence) if evidence else '')


def identified_law(observations: Sequence[Observation], model: Optional[str] = None,
                   configured: Optional[Friction] = None,
                   limits: Optional[Dict[str, Any]] = None,
                   odometry: Optional[SeenOdometry] = None,
                   design: bool = True, predictor: Optional[Predictor] = None
                   ) -> IdentifiedLaw:
    """
    Compare the models, fit the one asked (else the preferred), design the next experiment.

    Args:
        observations: the cycles ({'params', 'measured', 'uncertainty'}).
        model: the model to report (its law and intervals); None: the preferred one, or of
            two that fit equally the configured law's kind if it is one of them, else the
            first.
        configured: the Friction configured in force (reported normalised), or None.
        limits: the hardware limits for the experiments; None: none.
        odometry: the sensor seen in the bags; None: no sensor bound.
        design: also find the next experiment and, for two that fit equally, the stroke
            that would tell them apart.
        predictor: the stroke cache.

    Returns:
        The IdentifiedLaw with its comparison; no law (and the reason) if the model is
        not identifiable.
    """
    predictor = predictor or Predictor()
    comparison, scores = compare(observations, predictor)
    if model is None:
        model = _reported(comparison, configured)
    common = {'configured': normalised(configured) if configured is not None else None}
    score = scores.scores[model]
    solution = scores.solutions.get(model)
    if solution is None or not score.identified:
        reason = score.reason or f'{model}: not identifiable'
        if design and comparison.equal:
            comparison = _separated(comparison, scores, observations, predictor, limits,
                                    odometry)
        return IdentifiedLaw(model, len(observations), reason=reason, comparison=comparison,
                             **common)
    fitted = fit_of(solution)
    following = None
    if design:
        found = next_experiment(fitted, observations, predictor, limits, odometry)
        following = NextExperiment.from_dict(found) if found else None
        if comparison.equal:
            comparison = _separated(comparison, scores, observations, predictor, limits,
                                    odometry, fitted)
    return IdentifiedLaw(model, fitted.cycles,
                         {n: Coefficient(e['value'], e['low'], e['high'])
                          for n, e in fitted.law.items()},
                         fitted.residual_rms, tuple(fitted.residuals),
                         next_experiment=following, comparison=comparison, **common)


def _reported(comparison: Comparison, configured) -> str:
    if comparison.preferred is not None:
        return comparison.preferred
    if comparison.equal:
        kind = default_model(configured) if configured is not None else None
        return kind if kind in comparison.equal else comparison.equal[0]
    return 'dry'


def _separated(comparison, scores, observations, predictor, limits, odometry, fitted=None):
    """Return the comparison with the stroke that tells its equal models apart."""
    thetas = {m: scores.solutions[m].theta for m in comparison.equal}
    if fitted is None:
        fitted = fit_of(scores.solutions[comparison.equal[0]])
    found = separation(thetas, observations, predictor, limits, odometry,
                       fitted.typical_variance, fitted.scale)
    return dataclasses.replace(comparison, separation=found)
