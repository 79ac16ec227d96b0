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
Substrate identification: fit the friction law (2.1) to measured cycles (no ROS).

Quasi-static motion does not change when the whole law is scaled (section 3.1), so only
ratios are identifiable; the law is reported normalised, tau_minus + tau_plus = 1 when
it has a yield part, else mu_minus + mu_plus = 1. A dry law (alpha) needs one breather
(3.15), a Newtonian law (beta) one breather (3.17); both are rate independent, so a
breather cannot tell them apart. A Bingham law needs strokes at more than one rate:
tau / mu sets a velocity scale (Table 1).

The fit is weighted least squares (weights 1 / u^2 from each cycle's uncertainty, equal
weights if unknown) by projected Levenberg-Marquardt; 95 % intervals come from the
linearised covariance scaled by the residual variance, with Student's t quantile.
core.comparison compares the models; core.experiment designs the next experiment.
"""

from dataclasses import dataclass
import math
from typing import Any, Dict, List, Optional, Sequence, Set, Tuple

import numpy as np

from . import params as schema
from .arrays import FloatArray
from .friction import Friction
from .schedule import batch_cycle_displacements
from .strokes import Stroke
from .theory import predict

MODELS = ('dry', 'newtonian', 'bingham')
NAMES = {'dry': ('tau_minus',), 'newtonian': ('mu_minus',),
         'bingham': ('tau_minus', 'mu_minus', 'mu_plus')}
BOUNDS = {'tau_minus': (0.0, 1.0), 'mu_minus': (0.0, math.inf), 'mu_plus': (0.0, math.inf)}
# Student's t, two-sided 95 %, for 1..30 degrees of freedom
_T975 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201,
         2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074,
         2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042)
GAIT_KEYS = ('gait.type', 'body.length', 'body.segments', 'gait.period', 'gait.amplitude',
             'gait.segment_fraction', 'gait.stride_delta', 'gait.stride_lambda',
             'gait.stride_h', 'gait.wave_epsilon', 'gait.wave_width', 'gait.wave_speed',
             'gait.vertices', 'gait.leg_durations', 'gait.rate')

# A cycle: {'params': gait params, 'measured': [m], 'uncertainty': [m] or None or -1}
Observation = Dict[str, Any]
# A stroke's gait parameters as a hashable tuple of (key, value), GAIT_KEYS order
StrokeKey = Tuple[Tuple[str, Any], ...]


def t975(dof: int) -> float:
    """Two-sided 95 % quantile of Student's t (Cornish-Fisher beyond the table)."""
    if dof <= 0:
        return math.inf
    if dof <= len(_T975):
        return _T975[dof - 1]
    z = 1.959963984540054
    return z + (z ** 3 + z) / (4 * dof) + (5 * z ** 5 + 16 * z ** 3 + 3 * z) / (96 * dof ** 2)


def law_of(model: str, theta: Sequence[float]) -> Friction:
    """Return the normalised law of a model's free coefficients."""
    if model == 'dry':
        return Friction(theta[0], 1.0 - theta[0])
    if model == 'newtonian':
        return Friction(0.0, 0.0, theta[0], 1.0 - theta[0])
    return Friction(theta[0], 1.0 - theta[0], theta[1], theta[2])


def normalised(friction: Friction) -> Dict[str, float]:
    """Return the law scaled: tau_- + tau_+ = 1 (a yield part), else mu_- + mu_+ = 1."""
    total = friction.tau_minus + friction.tau_plus
    if total <= 0.0:
        total = friction.mu_minus + friction.mu_plus
    return {k: v / total for k, v in friction.as_dict().items()}


def stroke_key(params: Dict[str, Any]) -> StrokeKey:
    """Return the gait parameters that make a stroke, hashable (lists become tuples)."""
    return tuple((k, tuple(params[k]) if isinstance(params[k], list) else params[k])
                 for k in GAIT_KEYS if k in params)


class Predictor:
    """One cycle's displacement of a stroke on a law: the paper's closed form, else the core."""

    def __init__(self):
        self.strokes: Dict[StrokeKey, Tuple[Stroke, float]] = {}

    def stroke(self, params: Dict[str, Any]) -> Tuple[Stroke, float]:
        """Return the stroke of gait params and its setpoint rate [Hz], built once."""
        key = stroke_key(params)
        if key not in self.strokes:
            self.strokes[key] = (schema.build_stroke(dict(schema.DEFAULTS, **params)),
                                 params.get('gait.rate', schema.DEFAULTS['gait.rate']))
        return self.strokes[key]

    def displacements(self, keys: Sequence[StrokeKey], friction: Friction) -> FloatArray:
        """Return each registered stroke's displacement [m] of x1 per cycle on `friction`."""
        values = {}
        for key in keys:
            if key in values:
                continue  # cycles of one stroke: one prediction
            stroke, rate = self.strokes[key]
            paper = predict(stroke, friction)
            if paper.displacement is not None and paper.admissible:
                values[key] = paper.displacement
            else:
                values[key] = batch_cycle_displacements([stroke], [friction], rate)[0]
        return np.array([values[key] for key in keys], dtype=float)


@dataclass
class Fit:
    """The outcome: coefficients with 95 % intervals, residuals, the next experiment."""

    model: str
    law: dict
    cycles: int
    residuals: list
    residual_rms: float
    covariance: np.ndarray
    next_experiment: dict
    theta: np.ndarray = None       # the free coefficients (law_of)
    typical_variance: float = 0.0  # [m^2] a cycle of the data's typical weight
    scale: float = 1.0             # a cycle's variance over its stated u^2 (>= 1 if known)
    information: np.ndarray = None  # Fisher information of theta (singular: not identified)


def _clip(names, theta):
    return np.array([min(max(v, BOUNDS[n][0]), BOUNDS[n][1]) for n, v in zip(names, theta)])


def _start(model, evaluate, names):
    """Start the local fit at the best point of a coarse grid (the problem is not convex)."""
    if model == 'bingham':
        grid = [(a, m, p) for a in (0.2, 0.5, 0.8)
                for m in (0.0, 0.1, 1.0, 10.0) for p in (0.0, 0.1, 1.0, 10.0)]
    else:
        grid = [(v,) for v in np.linspace(0.02, 0.98, 25)]
    costs = [evaluate(np.array(g)) for g in grid]
    return np.array(grid[int(np.argmin(costs))], dtype=float)


def _jacobian(f, theta, names, base):
    columns = []
    for i, name in enumerate(names):
        step = 1e-6 * max(1.0, abs(theta[i]))
        low, high = BOUNDS[name]
        up, down = theta.copy(), theta.copy()
        up[i] = min(theta[i] + step, high)
        down[i] = max(theta[i] - step, low)
        if up[i] == down[i]:
            columns.append(np.zeros_like(base))
            continue
        columns.append((f(up) - f(down)) / (up[i] - down[i]))
    return np.column_stack(columns)


@dataclass
class Solution:
    """A model's least-squares fit: its coefficients, residuals and weighted Jacobian."""

    model: str
    theta: np.ndarray
    y: np.ndarray          # measured [m]
    residual: np.ndarray   # measured - fitted [m]
    weights: np.ndarray    # 1 / u^2 (an unknown u: the known ones' mean; all unknown: 1)
    known: np.ndarray      # the cycles whose uncertainty is known
    jacobian: np.ndarray   # d fitted / d theta, rows scaled by sqrt(weights / max)


def observed(observations: Sequence[Observation],
             predictor: Predictor) -> Tuple[List[StrokeKey], FloatArray, FloatArray]:
    """Return (stroke keys, measured, uncertainties) of observations; strokes registered."""
    keys = [stroke_key(o['params']) for o in observations]
    for o in observations:
        predictor.stroke(o['params'])
    y = np.array([o['measured'] for o in observations], dtype=float)
    return keys, y, uncertainties(observations)


def uncertainties(observations: Sequence[Observation]) -> FloatArray:
    """
    Return the observations' uncertainties [m], -1 where unknown.

    Args:
        observations: [{'uncertainty': u [m], or None (or absent) if unknown, ...}].

    Returns:
        The array; an unknown one weighs as the known ones do on average (solve).
    """
    return np.array([-1.0 if o.get('uncertainty') is None else o['uncertainty']
                     for o in observations], dtype=float)


def unidentifiable(model: str, keys: Sequence[StrokeKey], cycles: int) -> str:
    """Return why `model` is not identifiable from cycles of strokes `keys`, else ''."""
    names = NAMES[model]
    if cycles <= len(names):
        return f'{model}: {cycles} cycle(s) cannot fit {len(names)} coefficient(s)'
    if model != 'bingham':
        return ''
    if len(periods(keys)) < 2:
        return ('bingham: strokes at more than one rate (gait.period) are needed; '
                'tau/mu sets a velocity scale')
    distinct = {(dict(k)['gait.period'], dict(k).get('gait.amplitude')) for k in keys}
    if len(distinct) < 3:
        return ('bingham: at least 3 distinct strokes (period, amplitude) are needed for 3 '
                f'ratios, got {len(distinct)}')
    return ''


def periods(keys: Sequence[StrokeKey]) -> Set[float]:
    """Return the distinct gait.period [s] of stroke keys."""
    return {dict(k)['gait.period'] for k in keys}


def solve(observations: Sequence[Observation], model: str, predictor: Predictor) -> Solution:
    """
    Fit `model` by weighted least squares, identifiable or not.

    Args:
        observations: [{'params': gait params, 'measured' [m], 'uncertainty' [m] or -1}].
        model: dry, newtonian or bingham.
        predictor: the stroke cache.

    Returns:
        The Solution at the best point found (on a ridge, one of its points).
    """
    names = NAMES[model]
    keys, y, u = observed(observations, predictor)
    known = u > 0.0
    weights = np.where(known, 1.0 / np.where(known, u, 1.0) ** 2,
                       1.0 / np.mean(u[known]) ** 2 if known.any() else 1.0)
    sqrt_w = np.sqrt(weights / weights.max())

    def model_values(theta: FloatArray) -> FloatArray:
        """Predicted displacements [m] per cycle at coefficients theta."""
        return predictor.displacements(keys, law_of(model, theta))

    def cost(theta: FloatArray) -> float:
        """Weighted sum of squared residuals [m^2] at theta."""
        r = (y - model_values(theta)) * sqrt_w
        return float(r @ r)

    theta = _start(model, cost, names)
    damping, current = 1e-3, cost(theta)
    for _ in range(100):
        values = model_values(theta)
        jac = _jacobian(model_values, theta, names, values) * sqrt_w[:, None]
        residual = (y - values) * sqrt_w
        normal = jac.T @ jac
        gradient = jac.T @ residual
        improved = False
        for _ in range(12):
            step = np.linalg.solve(normal + damping * np.diag(np.diag(normal) + 1e-18),
                                   gradient)
            trial = _clip(names, theta + step)
            trial_cost = cost(trial)
            if trial_cost < current:
                improved = True
                converged = current - trial_cost <= 1e-14 * max(current, 1e-300)
                theta, current, damping = trial, trial_cost, max(damping / 3.0, 1e-9)
                break
            damping *= 4.0
        if not improved or converged:
            break
    values = model_values(theta)
    jac = _jacobian(model_values, theta, names, values) * sqrt_w[:, None]
    return Solution(model, theta, y, y - values, weights, known, jac)


def fit(observations: Sequence[Observation], model: str, predictor: Optional[Predictor] = None,
        design: bool = True) -> Fit:
    """
    Fit `model` to observations [{'params': gait params, 'measured', 'uncertainty'}].

    Raises ValueError naming what is missing if the model is not identifiable from them.
    `design`: also find the next experiment (next_experiment; no hardware limits, the
    data's typical noise: core.experiment.next_experiment takes both).
    """
    if model not in MODELS:
        raise ValueError(f'model must be one of {", ".join(MODELS)}, got {model!r}')
    predictor = predictor or Predictor()
    keys, _, _ = observed(observations, predictor)
    reason = unidentifiable(model, keys, len(observations))
    if reason:
        raise ValueError(reason)
    solution = solve(observations, model, predictor)
    result = fit_of(solution)
    if design:
        from .experiment import next_experiment
        result.next_experiment = next_experiment(result, observations, predictor)
    return result


def fit_of(solution: Solution) -> Fit:
    """Return the Fit of a Solution: intervals from the linearised covariance."""
    names, weights, jac = NAMES[solution.model], solution.weights, solution.jacobian
    sqrt_w = np.sqrt(weights / weights.max())
    dof = len(solution.y) - len(names)
    variance = float(((solution.residual * sqrt_w) ** 2).sum()) / dof
    # the variance of a weight-1 observation: the scatter, but never below what the cycles'
    # own uncertainties say (a few cycles can scatter less than their noise by chance)
    if solution.known.all():
        variance = max(variance, 1.0 / float(weights.max()))
    covariance = variance * np.linalg.pinv(jac.T @ jac)
    law = _intervals(solution.model, solution.theta, covariance, t975(dof))
    residual = solution.residual
    rms = float(np.sqrt(np.mean(residual ** 2)))
    return Fit(solution.model, law, len(residual), [float(r) for r in residual], rms,
               covariance, {}, solution.theta,
               variance / float(np.mean(weights / weights.max())),
               variance * float(weights.max()), jac.T @ jac / max(variance, 1e-200))


def _intervals(model: str, theta: FloatArray, covariance: FloatArray,
               quantile: float) -> Dict[str, Dict[str, float]]:
    """Each normalised coefficient: value, low, high (95 %); dependent ones propagated."""
    names = NAMES[model]
    sd = np.sqrt(np.maximum(np.diag(covariance), 0.0))

    def entry(value: float, half: float, low: float = 0.0,
              high: float = math.inf) -> Dict[str, float]:
        """Value and its interval value +- half, clipped to [low, high]."""
        return {'value': float(value), 'low': float(max(value - half, low)),
                'high': float(min(value + half, high))}
    law = {}
    for i, name in enumerate(names):
        law[name] = entry(theta[i], quantile * sd[i], *BOUNDS[name])
    if model in ('dry', 'bingham'):
        law['tau_plus'] = entry(1.0 - theta[0], quantile * sd[0], 0.0, 1.0)
    if model == 'newtonian':
        law['mu_plus'] = entry(1.0 - theta[0], quantile * sd[0], 0.0, 1.0)
    return law


def default_model(friction: Friction) -> str:
    """Return the model of a law: dry without mu, Newtonian without tau, else Bingham."""
    return 'dry' if friction.is_dry else 'newtonian' if friction.is_newtonian else 'bingham'
