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
The next experiment: a stroke the robot can run and measure that teaches the most (no ROS).

Candidates are the strokes seen, their amplitude scaled and their period from the
shortest the hardware and the sensor allow to four times the longest seen; a candidate
the gait generator would refuse (core.hardware.check_limits) or whose cycles the odometry
seen could not judge (core.hardware.min_period) is not one. Each is scored by the
linearised Fisher information its cycles add, with the per-cycle uncertainty the
estimator would state for it: simulated on the sensor seen in the bags (core.sensor.seen),
the fitted law standing for the robot's. `separation` finds the stroke whose prediction
differs most, in units of that uncertainty, between two laws that fit equally.
"""

import math
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import params as schema
from .arrays import FloatArray, StampArray
from .contract import GaitDescription, Separation
from .estimation import CycleTracker
from .friction import Friction
from .hardware import check_limits, min_period, peak_rate, SAMPLES_PER_CYCLE
from .identify import _jacobian, Fit, law_of, NAMES, Observation, Predictor, stroke_key
from .schedule import Schedule
from .sensor import measured_run, seen, SeenOdometry, SensorModel

# (z_0.975 + z_0.95)^2: a difference d measured with sd s over n cycles is found at the
# 5 % level with 95 % power when n d^2 / s^2 >= this
POWER_95 = (1.959963984540054 + 1.6448536269514722) ** 2
PERIODIC = ('breathing', 'constant_length', 'composite_stride', 'polygon')
AMPLITUDE = ('breathing', 'constant_length')
SIMULATED = 8  # candidates whose uncertainty is simulated (the best by the data's noise)


class Bench:
    """What bounds and measures a candidate: the limits, the odometry seen, a cache."""

    def __init__(self, predictor: Predictor, limits: Optional[dict] = None,
                 odometry: Optional[SeenOdometry] = None):
        self.predictor = predictor
        self.limits = dict(limits or {})
        self.odometry = odometry
        self.shortest = (min_period(odometry.sensor.rate, odometry.largest_gap)
                         if odometry is not None else 0.0)
        self._uncertainty = {}

    def described(self) -> dict:
        """Return what bounded the search, by name (NextExperiment.limits)."""
        found = {k: v for k, v in self.limits.items() if math.isfinite(v)}
        if self.odometry is not None:
            found.update({'odometry.rate': self.odometry.sensor.rate,
                          'odometry.largest_gap': self.odometry.largest_gap,
                          'odometry.min_period': self.shortest})
        return found

    def admissible(self, params: Dict[str, Any]) -> Optional[float]:
        """Return the stroke's peak rate [m/s] if the robot can run and judge it, else None."""
        try:
            stroke = schema.build_stroke(dict(schema.DEFAULTS, **params))
            schedule = Schedule.of(stroke, params.get('gait.rate', schema.DEFAULTS['gait.rate']))
            if self.limits:
                check_limits(schedule, dict(schema.DEFAULTS, **self.limits))
        except (schema.ParamError, ValueError):
            return None
        # the sensor's bound, and as many setpoints a cycle (the prediction is the stroke's,
        # the robot runs its setpoints)
        if stroke.period < self.shortest or schedule.samples < SAMPLES_PER_CYCLE:
            return None
        return peak_rate(schedule)

    def lengths_fit(self, params: dict) -> bool:
        """Tell whether the stroke's lengths are within the limits (any period)."""
        try:
            stroke = schema.build_stroke(dict(schema.DEFAULTS, **params))
            schedule = Schedule.of(stroke, params.get('gait.rate', schema.DEFAULTS['gait.rate']))
            limits = dict(schema.DEFAULTS, **self.limits)
            limits['commands.max_rate'] = math.inf
            check_limits(schedule, limits)
        except (schema.ParamError, ValueError):
            return False
        return True

    def fastest(self, params: dict) -> float:
        """Return the shortest period [s] of a periodic stroke the limits and sensor allow."""
        stroke = schema.build_stroke(dict(schema.DEFAULTS, **params))
        schedule = Schedule.of(stroke, params.get('gait.rate', schema.DEFAULTS['gait.rate']))
        limit = self.limits.get('commands.max_rate', math.inf)
        # the rates scale as 1 / period; a little margin for the setpoint grid's secants
        by_rate = stroke.period * peak_rate(schedule) / limit * 1.001 if math.isfinite(
            limit) and limit > 0.0 else 0.0
        return math.ceil(max(by_rate, self.shortest) * 1000.0) / 1000.0

    def uncertainty(self, params: Dict[str, Any], friction: Friction) -> Optional[float]:
        """
        Return the per-cycle uncertainty the estimator would state for the stroke [m].

        Simulated: 3 cycles on the sensor seen, the body on `friction`; inf if a cycle
        went unjudged; None without odometry.
        """
        if self.odometry is None:
            return None
        key = (stroke_key(params), friction)
        if key not in self._uncertainty:
            self._uncertainty[key] = simulated_uncertainty(params, friction,
                                                           self.odometry.sensor)
        return self._uncertainty[key]


def simulated_cycles(params: Dict[str, Any], friction: Friction, sensor: SensorModel,
                     cycles: int = 3,
                     seed: int = 0) -> Tuple[List[Observation], StampArray, FloatArray]:
    """
    Return what the estimator makes of a sensor on a robot running a stroke.

    Args:
        params: the gait parameters (defaults for the rest).
        friction: the robot's law.
        sensor: the SensorModel.
        cycles, seed: cycles run from 0, and the sensor's random seed.

    Returns:
        (observations as core.identify.fit takes them, the odometry's stamps [ns], x [m]).
    """
    params = dict(schema.DEFAULTS, **params)
    schedule = Schedule.of(schema.build_stroke(params), params['gait.rate'])
    tracker = CycleTracker()
    tracker.set_gait(GaitDescription.from_dict({'params': params, 'start_ns': 0,
                                                'schedule': schedule.describe()}), friction)
    stamps, x = measured_run(schedule, friction, cycles, sensor, seed)
    found = []
    for stamp, value in zip(stamps, x):
        found += [{'params': params, 'measured': r.measured, 'uncertainty': r.uncertainty}
                  for r in tracker.add(int(stamp), float(value), friction)]
    return found, stamps, x


def simulated_runs(friction: Friction, strokes: Sequence[Dict[str, Any]], sensor: SensorModel,
                   cycles: int = 3,
                   seed: int = 0) -> Tuple[List[Observation], Optional[SeenOdometry]]:
    """
    Return (observations, SeenOdometry) of one run per stroke (gait params), seeded apart.

    What a robot on `friction` measured by `sensor` gives `crawler identify`: stroke k's
    sensor has seed 100 seed + k.
    """
    observations, odometry = [], None
    for k, stroke in enumerate(strokes):
        found, stamps, x = simulated_cycles(stroke, friction, sensor, cycles, 100 * seed + k)
        observations += found
        this = seen(stamps, x)
        odometry = this if odometry is None else odometry.merged(this)
    return observations, odometry


def simulated_uncertainty(params: Dict[str, Any], friction: Friction, sensor: SensorModel,
                          cycles: int = 3,
                          seed: int = 0) -> float:
    """Return the RMS uncertainty [m] the estimator states of simulated cycles (inf: unjudged)."""
    found, _, _ = simulated_cycles(params, friction, sensor, cycles, seed)
    if len(found) < cycles:
        return math.inf
    known = [o['uncertainty'] for o in found if (o['uncertainty'] or 0.0) > 0.0]
    return math.sqrt(sum(u * u for u in known) / len(known)) if known else 0.0


def _variants(params: dict, bench: Bench) -> list:
    """Candidate strokes of one seen stroke: amplitudes and periods within the limits."""
    kind = params.get('gait.type')
    if kind not in PERIODIC:
        return []
    amplitude = params.get('gait.amplitude', schema.DEFAULTS['gait.amplitude'])
    scales = (0.5, 1.0, 2.0, 4.0) if kind in AMPLITUDE else (1.0,)
    found = []
    for scale in scales:
        shape = dict(params)
        if kind in AMPLITUDE:
            shape['gait.amplitude'] = _within_lengths(dict(params), amplitude * scale, bench)
            if shape['gait.amplitude'] is None:
                continue
        try:
            shortest = bench.fastest(shape)
        except (schema.ParamError, ValueError):
            continue
        period = params.get('gait.period', schema.DEFAULTS['gait.period'])
        for trial in {shortest, *(period * f for f in (0.25, 0.5, 1.0, 2.0, 4.0))}:
            if trial >= shortest:
                found.append(dict(shape, **{'gait.period': trial}))
    return found


def _within_lengths(params: dict, amplitude: float, bench: Bench):
    """Return `amplitude`, shrunk to the largest the length limits allow (None: none)."""
    def fits(value: float) -> bool:
        """Whether the stroke at amplitude `value` [m] keeps within the length limits."""
        return bench.lengths_fit(dict(params, **{'gait.amplitude': value}))
    if fits(amplitude):
        return amplitude
    low, high = 0.0, 1.0  # bisect the fraction of `amplitude`
    for _ in range(40):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if fits(amplitude * middle) else (low, middle)
    # to a tenth of a millimetre, towards zero: a value a user can type
    value = math.copysign(math.floor(abs(amplitude * low) * 1e4) / 1e4, amplitude)
    return value if value != 0.0 and fits(value) else None


def next_experiment(fit: Fit, observations: Sequence[Observation], predictor: Predictor,
                    limits: Optional[Dict[str, Any]] = None,
                    odometry: Optional[SeenOdometry] = None) -> Dict[str, Any]:
    """
    Return the stroke whose cycles would shrink the widest interval most.

    Args:
        fit: the fit of an identified model.
        observations: its cycles (their strokes are the candidates' seeds).
        predictor: the stroke cache of the fit.
        limits: the hardware limits (`commands.min_length` ...); None: none.
        odometry: the sensor seen in the bags; None: every candidate's cycles are taken
            to have the data's typical variance and no sensor bound applies.

    Returns:
        The NextExperiment's dict ({} if no candidate is admissible): as many cycles as
        the data have per stroke; sd_after linearised (Fisher information).
    """
    bench = Bench(predictor, limits, odometry)
    names = NAMES[fit.model]
    widths = [fit.law[n]['high'] - fit.law[n]['low'] for n in names]
    widest = int(np.argmax(widths))
    seen = {stroke_key(o['params']): o['params'] for o in observations}
    per_stroke = max(1, round(len(observations) / len(seen)))
    theta = np.array(fit.theta, dtype=float)
    friction = law_of(fit.model, theta)
    scored = []
    for params in seen.values():
        for candidate in _variants(params, bench):
            rate = bench.admissible(candidate)
            if rate is None:
                continue
            row = _row(predictor, candidate, fit.model, theta)
            scored.append((_sd_after(fit, row, per_stroke, fit.typical_variance, widest),
                           candidate, row, rate))
    if odometry is not None:  # the best few by the data's noise, then by the sensor's
        best = sorted(scored, key=lambda s: s[0])[:SIMULATED]
        scored = []
        for _, candidate, row, rate in best:
            u = bench.uncertainty(candidate, friction)
            variance = fit.scale * u * u
            scored.append((_sd_after(fit, row, per_stroke, variance, widest), candidate,
                           row, rate, u))
    scored = [s for s in scored if math.isfinite(s[0])]
    if not scored:
        return {}
    choice = min(scored, key=lambda s: s[0])
    sd_after, candidate, rate = choice[0], choice[1], choice[3]
    document = {'coefficient': names[widest], 'cycles': per_stroke,
                'gait.type': candidate.get('gait.type'),
                'gait.amplitude': candidate.get('gait.amplitude',
                                                schema.DEFAULTS['gait.amplitude']),
                'gait.period': candidate['gait.period'],
                'sd_now': math.sqrt(max(fit.covariance[widest, widest], 0.0)),
                'sd_after': sd_after, 'peak_rate': rate}
    if odometry is not None:
        document.update(uncertainty=choice[4],
                        samples_per_cycle=candidate['gait.period'] * odometry.sensor.rate)
    document['limits'] = bench.described()
    return document


def _row(predictor: Predictor, params: dict, model: str, theta) -> np.ndarray:
    """Return d displacement / d theta of one stroke's cycle (1 x p)."""
    key = stroke_key(params)
    predictor.stroke(params)

    def displacement(t: FloatArray) -> FloatArray:
        """Predict the stroke's displacement [m] per cycle at coefficients t."""
        return predictor.displacements([key], law_of(model, t))
    return _jacobian(displacement, theta, NAMES[model], displacement(theta))


def _sd_after(fit: Fit, row, cycles: int, variance: float, index: int) -> float:
    """Return coefficient `index`'s sd after `cycles` cycles of variance [m^2] (inf: none)."""
    if not (variance > 0.0 and math.isfinite(variance)):
        return math.inf
    after = fit.information + cycles * row.T @ row / variance
    if np.linalg.matrix_rank(after) < after.shape[0]:
        return math.inf
    return math.sqrt(max(float(np.linalg.inv(after)[index, index]), 0.0))


def separation(thetas: Dict[str, Sequence[float]], observations: Sequence[Observation],
               predictor: Predictor, limits: Optional[Dict[str, Any]] = None,
               odometry: Optional[SeenOdometry] = None,
               variance: float = 0.0, scale: float = 1.0) -> Separation:
    """
    Return the stroke that would tell two models apart that fit the data equally.

    On one segment every stroke is a breather: the body's length l(t) is all it can
    change. There a dry law (3.14) and a Newtonian one (3.16) give the same x1-dot for
    alpha = beta / (beta + 1), whatever l(t); two such laws that fit the same breathers
    are that pair, so no stroke can tell them apart. On N >= 2 segments a breather
    (3.2), a constant-length crawler (3.24) and the composite stride (3.25, 3.28) are
    the same for the pair too; a stroke that stretches the segments unequally is not
    (docs/real-robot.md derives one segment alone). Candidates: the reference shape and
    one moved by delta (cos a, sin a) on the first and last segment, a in 15 degree steps.

    Args:
        thetas: the fitted coefficients of each model, by model (two models).
        observations: the cycles fitted (their body, rate, amplitude and period).
        predictor: the stroke cache.
        limits, odometry: as next_experiment.
        variance: a cycle's variance without odometry [m^2] (the data's typical).
        scale: the factor on the stated u^2 (Fit.scale).

    Returns:
        The Separation (cycles for 95 % power at the 5 % level).
    """
    models = tuple(thetas)
    params = dict(schema.DEFAULTS, **observations[0]['params'])
    segments, length = params['body.segments'], params['body.length']
    if segments == 1:
        return Separation(models, False, NO_STROKE)
    bench = Bench(predictor, limits, odometry)
    laws = {m: law_of(m, np.array(t, dtype=float)) for m, t in thetas.items()}
    amplitude = max(abs(o['params'].get('gait.amplitude', 0.1)) for o in observations)
    period = float(np.median([o['params'].get('gait.period', 1.0) for o in observations]))
    scored = []
    for candidate in _unequal_strokes(params, segments, length, amplitude, period, bench):
        if bench.admissible(candidate) is None:
            continue
        predicted = {m: float(_displacement(predictor, candidate, law))
                     for m, law in laws.items()}
        difference = abs(predicted[models[0]] - predicted[models[1]])
        scored.append((difference, candidate, predicted))
    scored.sort(key=lambda s: -s[0])
    best = None
    for difference, candidate, predicted in scored[:SIMULATED]:
        u = bench.uncertainty(candidate, laws[models[0]])
        spread = variance if u is None else scale * u * u
        if spread > 0.0 and math.isfinite(spread) and difference > 0.0:
            score = difference / math.sqrt(spread)
            if best is None or score > best[0]:
                best = (score, candidate, predicted, u, spread, difference)
    if best is None or best[5] <= 1e-9 * max(abs(v) for v in best[2].values()):
        return Separation(models, False, 'no stroke within the limits found that tells them '
                          'apart (the unequal strokes tried predict the same)')
    _, candidate, predicted, u, spread, difference = best
    cycles = max(3, math.ceil(POWER_95 * spread / difference ** 2))
    keys = ('gait.type', 'gait.vertices', 'gait.period', 'body.segments')
    return Separation(models, True, f'a stroke that stretches the segments unequally '
                      f'(no breather, no constant length): {cycles} cycles of it predict '
                      f'{predicted[models[0]]:.4g} m on {models[0]}, {predicted[models[1]]:.4g}'
                      f' m on {models[1]}', {k: candidate[k] for k in keys}, cycles,
                      predicted, u)


NO_STROKE = ('no stroke can tell them apart: a one-segment crawler only breathes, and on '
             'any length history l(t) dry (3.14) and Newtonian (3.16) give the same x1-dot '
             'for alpha = beta / (beta + 1)')


def _unequal_strokes(params, segments, length, amplitude, period, bench):
    """Two-vertex polygons: the reference shape and one moved unequally on two segments."""
    reference = np.full(segments, length / segments)
    for scale in (1.0, 2.0):
        for angle in np.radians(np.arange(0.0, 180.0, 15.0)):
            moved = reference.copy()
            moved[0] += amplitude * scale * math.cos(angle)
            moved[-1] += amplitude * scale * math.sin(angle)
            if np.any(moved <= 0.0):
                continue
            shape = dict(params, **{'gait.type': 'polygon', 'gait.period': period,
                                    'gait.vertices': [float(v) for v in
                                                      np.concatenate([reference, moved])]})
            try:
                yield dict(shape, **{'gait.period': max(period, bench.fastest(shape))})
            except (schema.ParamError, ValueError):
                continue


def _displacement(predictor: Predictor, params: dict, friction) -> float:
    key = stroke_key(params)
    predictor.stroke(params)
    return predictor.displacements([key], friction)[0]
