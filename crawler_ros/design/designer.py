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
design(): the best stroke of a family, or of every family, for a body, a law and limits.

Each family is searched by CMA-ES with restarts (search.py) over its unit cube
(families.py); the best point is tidied (its speed fractions set to 1 where that costs
nothing: the fastest of equal strokes), slowed until its own schedule passes the limits
exactly as the gait generator checks them (core.hardware), and evaluated on the schedule
that `crawler simulate` integrates. docs/design.md gives the objectives and the optima.
"""

from dataclasses import dataclass, field, replace
import math
import time
from typing import Callable, Optional, Sequence

from crawler_ros.core import hardware
from crawler_ros.core import strokes as st
from crawler_ros.core.friction import Friction
from crawler_ros.core.params import ParamError
from crawler_ros.core.schedule import batch_cycle_displacements, NS, Schedule
from crawler_ros.design import families as fam
from crawler_ros.design.evaluate import (evaluate, evaluate_legs, evaluate_metrics,
                                         LEGS_ONLY, OBJECTIVES)
from crawler_ros.design.search import maximise, RESTARTS
import numpy as np

# The low quantile a robust design maximises, over ROBUST_LAWS laws within the intervals.
QUANTILE = 0.1
ROBUST_LAWS = 32
# The search's estimate of a smooth stroke: at most this many setpoints a cycle (the
# final evaluation takes every setpoint at gait.rate).
SEARCH_SAMPLES = 256


@dataclass(frozen=True)
class LawSet:
    """
    The law designed for: nominal, and (robust design) laws drawn within its intervals.

    intervals: {coefficient: (low, high)} of the free coefficients, None for a law known
    exactly; model: identify's 'dry', 'newtonian' or 'bingham' (how the normalised law's
    dependent coefficient follows: tau_plus = 1 - tau_minus, or mu_plus = 1 - mu_minus).
    """

    nominal: Friction
    intervals: Optional[dict] = None
    model: Optional[str] = None
    source: str = 'params'

    def draws(self, count: int, seed: int) -> np.ndarray:
        """Return (count, 4) laws: the nominal first, the others uniform in the intervals."""
        rng = np.random.default_rng(seed)
        laws = [np.array(self.nominal.law)]
        while len(laws) < count:
            law = self.nominal.as_dict()
            for name, (low, high) in self.intervals.items():
                law[name] = rng.uniform(low, high)
            if 'tau_minus' in self.intervals and self.model in ('dry', 'bingham'):
                law['tau_plus'] = 1.0 - law['tau_minus']
            if 'mu_minus' in self.intervals and self.model == 'newtonian':
                law['mu_plus'] = 1.0 - law['mu_minus']
            row = np.array([law[k] for k in ('tau_minus', 'tau_plus', 'mu_minus', 'mu_plus')])
            if resists_both(row):
                laws.append(np.maximum(row, 0.0))
        return np.array(laws)


def resists_both(law: Sequence[float]) -> bool:
    """Tell whether the law (2.1) resists motion both ways (else nothing crawls)."""
    tm, tp, mm, mp = law
    return (tm > 0.0 or mm > 0.0) and (tp > 0.0 or mp > 0.0)


@dataclass
class Design:
    """What design() returns: the stroke, its predictions and how it was found."""

    objective: str
    value: float
    family: str
    stroke: object
    gait: dict
    predicted: dict
    margins: dict
    baseline: dict
    families: dict
    evaluations: int
    seconds: float
    notes: list = field(default_factory=list)
    robust: Optional[dict] = None
    history: list = field(default_factory=list)


def design(body: fam.Body, law: LawSet, limits: fam.Limits, objective: str = 'speed',
           family: Optional[str] = None, robust: bool = False, seed: int = 0,
           progress: Optional[Callable[[str], None]] = None,
           restarts: int = RESTARTS, baseline: bool = True) -> Design:
    """
    Search the families for the stroke that maximises `objective` within `limits`.

    Args:
        body: N, L and the setpoint rate.
        law: the law (and its intervals, for a robust design).
        limits: the design box and the hardware's limits.
        objective: 'speed' [m/s], 'displacement' (per unit of actuator travel [m/m]) or
            'efficiency' (displacement per energy dissipated [m/J]).
        family: one of families.FAMILIES, or None for all of them.
        robust: maximise the QUANTILE of the objective over laws within the intervals.
        seed: of the search and of the laws drawn.
        progress: called with one line per restart of each family.
        restarts: of each family's search (IPOP: each doubles the population).
        baseline: also search the paper's families for the baseline (with `family`).

    Returns the best Design; `baseline` is the best of the paper's families (families.PAPER).
    """
    began = time.perf_counter()
    check_inputs(body, law, limits, objective, family, robust)
    laws = law.draws(ROBUST_LAWS, seed) if robust else np.array([law.nominal.law])
    wanted = [family] if family else list(fam.FAMILIES)
    searched = sorted(set(wanted) | (set(fam.PAPER) if baseline else set()),
                      key=fam.FAMILIES.index)
    found, evaluations = {}, 0
    for name in searched:
        start = _warm_start(name, found, body, limits)
        result = _search_family(fam.REGISTRY[name], body, law, laws, limits, objective, seed,
                                progress, start, restarts)
        found[name] = result
        evaluations += result.get('evaluations', 0)
    chosen = _best(found, wanted)
    if chosen is None:
        raise ParamError('no family builds a stroke within these limits: '
                         + '; '.join(f'{k}: {v["skipped"]}' for k, v in found.items()))
    paper = _best(found, fam.PAPER)
    result = found[chosen]
    notes = list(result['notes'])
    if result['value'] <= 0.0:
        notes.append('no stroke within these limits moves the crawler towards +x: the best '
                     'is the one that moves back least; the law favours -x (design for the '
                     'mirrored law, minus and plus swapped, to go that way)')
    return Design(objective=objective, value=result['value'], family=chosen,
                  stroke=result['stroke'], gait=result['gait'],
                  predicted=result['predicted'], margins=result['margins'],
                  baseline=_baseline(found, paper), families=_summary(found),
                  evaluations=evaluations, seconds=time.perf_counter() - began, notes=notes,
                  robust=result.get('robust'), history=result.get('history', []))


def _warm_start(name, found, body, limits):
    """Start the loop at the best polygon or composite stride: the loop holds both."""
    if name != 'loop':
        return None
    ranked = sorted((found[n]['value'], n) for n in ('composite_stride', 'polygon')
                    if 'value' in found.get(n, {}))
    if not ranked:
        return None
    best = found[ranked[-1][1]]
    shape = None
    if ranked[-1][1] == 'polygon':
        shape = np.reshape(best['z'][:-1], (fam.corners(body.segments), -1))
    return fam.REGISTRY['loop'].cube(best['stroke'], body, limits, shape)


def check_inputs(body: fam.Body, law: LawSet, limits: fam.Limits, objective: str,
                 family: Optional[str], robust: bool) -> None:
    """Raise ParamError naming what makes the problem meaningless."""
    if objective not in OBJECTIVES:
        raise ParamError(f'--objective must be one of {", ".join(OBJECTIVES)}, got '
                         f'{objective!r}')
    if family is not None and family not in fam.FAMILIES:
        raise ParamError(f'--family must be one of {", ".join(fam.FAMILIES)}, got {family!r}')
    if not resists_both(law.nominal.law):
        raise ParamError('the law resists motion in one direction only (tau and mu both 0 '
                         'on one side): no stroke moves the crawler, and the designer has '
                         'nothing to compare')
    if not limits.high > limits.low:
        raise ParamError(f'the length limits admit no stroke: commands.min_length '
                         f'{limits.low!r} m >= commands.max_length {limits.high!r} m')
    if not limits.low > 0.0:
        raise ParamError('commands.min_length must be > 0 for a design (2.3)')
    if not limits.max_rate > 0.0:
        raise ParamError('commands.max_rate is 0: the limits admit no stroke')
    if limits.max_force is not None and not limits.max_force > 0.0:
        raise ParamError('commands.max_force is 0: the limits admit no stroke')
    if not (math.isfinite(limits.max_period) and limits.max_period > 0.0):
        raise ParamError(f'--max-period must be > 0 s, got {limits.max_period!r}')
    if robust and not law.intervals:
        raise ParamError('--robust needs a law with intervals (--law, the output of '
                         '`crawler identify --json`)')


def _search_family(family, body, law, laws, limits, objective, seed, progress,
                   start=None, restarts=RESTARTS) -> dict:
    why = family.applies(body, limits)
    if why:
        return {'skipped': why}

    def score(points: np.ndarray) -> np.ndarray:
        """Return the objective (P,) of a population of the family's cube (-inf: none)."""
        return _score(family, np.asarray(points), body, limits, laws, objective)

    def report(restart: int, value: float, count: int) -> None:
        """Say the best objective value and the evaluations after a CMA-ES restart."""
        if progress is not None:
            progress(f'{family.name}: restart {restart + 1}/{restarts}, best {value:.6g} '
                     f'({count} evaluations)')
    best = maximise(score, family.dimension(body), seed, report, restarts, start=start,
                    budget=family.budget * family.dimension(body))
    if best.z is None or not np.isfinite(best.value):
        return {'skipped': 'no point of its cube builds a stroke within the limits',
                'evaluations': best.evaluations}
    z, value = _tidy(family, body, score, best.z, best.value)
    try:
        stroke = _within(family.stroke(z, body, limits), body, limits)
    except ParamError as error:
        return {'skipped': str(error), 'evaluations': best.evaluations}
    final = _final(stroke, family, body, law, laws, limits, objective)
    final.update(evaluations=best.evaluations, history=best.history, z=z,
                 notes=_notes(family, body, z, objective, stroke, limits))
    return final


def _score(family, points, body, limits, laws, objective):
    """Return the objective (P,) of a population (-inf where a point builds no stroke)."""
    values = np.full(len(points), -np.inf)
    if objective == 'efficiency' or limits.max_force is not None:
        return _score_metrics(family, points, body, limits, laws, objective)
    exact = np.ones(len(points), dtype=bool)
    if family.legs:
        vertices, durations, valid = family.population(points, body, limits)
        valid = valid & (durations.sum(axis=1) <= limits.max_period)
        exact = valid & False
        if isinstance(family, fam.SmoothFamily):
            # a stroke of fewer setpoints than phases: its own schedule, which differs
            exact = valid & (durations.sum(axis=1) * body.setpoint_rate <= fam.PHASES)
        rows = valid & ~exact
        if rows.any():
            cycles = evaluate_legs(vertices[rows], durations[rows], laws)
            values[rows] = _reduce(cycles.objective(objective))
    strokes = {}
    for i in np.flatnonzero(exact):
        try:
            stroke = family.stroke(points[i], body, limits)
        except ValueError:
            continue
        if stroke is not None and stroke.period <= limits.max_period:
            strokes[i] = stroke
    if strokes:
        cycles = evaluate(list(strokes.values()), laws, body.setpoint_rate, SEARCH_SAMPLES)
        values[list(strokes)] = _reduce(cycles.objective(objective))
    return values


def _score_metrics(family, points, body, limits, laws, objective):
    """Score the population through core.metrics: dissipation and peak force beside."""
    values = np.full(len(points), -np.inf)
    strokes = {}
    if family.legs:
        # as loops of their legs (a smooth stroke: of its PHASES samples), on their kinks
        vertices, durations, valid = family.population(points, body, limits)
        valid = valid & (durations.sum(axis=1) <= limits.max_period)
        for i in np.flatnonzero(valid):
            strokes[i] = st.Loop(vertices[i], durations[i])
    else:
        for i, z in enumerate(points):
            try:
                stroke = family.stroke(z, body, limits)
            except ValueError:
                continue
            if stroke is not None and stroke.period <= limits.max_period:
                strokes[i] = stroke
    if not strokes:
        return values
    cycles = evaluate_metrics(list(strokes.values()), laws, LEGS_ONLY)
    found = _reduce(cycles.objective(objective))
    if limits.max_force is not None:
        # on every law drawn: a robust design keeps the limit on all of them
        found = np.where(cycles.peak_force.max(axis=1) <= limits.max_force, found, -np.inf)
    values[list(strokes)] = found
    return values


def _reduce(values: np.ndarray) -> np.ndarray:
    """Return the objective over the laws (P, M): the one law, or the low QUANTILE."""
    return values[:, 0] if values.shape[1] == 1 else np.quantile(values, QUANTILE, axis=1)


def _speed_coordinates(family, body) -> list:
    """Return the indices of the speed fractions in the family's cube."""
    d = family.dimension(body)
    if family.name == 'loop':
        per = fam.shape_dimension(body.segments) + 1
        return [k * per + per - 1 for k in range(fam.corners(body.segments))]
    return [d - 1]


def _tidy(family, body, score, z, value):
    """Run the stroke at full rate where that loses nothing (rate-independent laws)."""
    fast = np.array(z, dtype=float)
    fast[_speed_coordinates(family, body)] = 1.0
    values = score([fast])
    if values[0] >= value - 1e-9 * abs(value):
        return fast, float(values[0])
    return z, value


def _within(stroke, body, limits):
    """Slow the stroke until its own schedule passes the limits as the gait generator checks."""
    params = {'commands.min_length': limits.low, 'commands.max_length': limits.high,
              'commands.max_rate': limits.max_rate}
    for _ in range(20):
        schedule = Schedule.of(stroke, body.setpoint_rate)
        fastest = hardware.peak_rate(schedule)
        if fastest <= limits.max_rate:
            hardware.check_limits(schedule, params)
            return stroke
        stroke = slower(stroke, fastest / limits.rate, body)
    raise ParamError(f'{stroke.kind}: no schedule of this stroke stays within '
                     f'commands.max_rate = {limits.max_rate!r} m/s')


def slower(stroke: st.Stroke, factor: float, body: fam.Body) -> st.Stroke:
    """Return the stroke run `factor` (> 1) times slower."""
    if isinstance(stroke, st.Loop):
        return st.Loop(stroke.vertices, fam.aligned(np.array(stroke.durations) * factor,
                                                    body.setpoint_rate))
    if isinstance(stroke, (st.SquareWave, st.PeristalticWave)):
        return replace(stroke, speed=stroke.speed / factor)
    if isinstance(stroke, st.Polygon) and stroke.params:
        p = stroke.params
        return st.composite_stride(p['delta'], p['lambda'], p['h'], stroke.period * factor)
    if isinstance(stroke, st.Polygon):
        return st.Polygon(stroke.vertices, stroke.period * factor)
    return replace(stroke, period=stroke.period * factor)


def _final(stroke, family, body, law, laws, limits, objective) -> dict:
    """Evaluate the stroke as `crawler simulate` will, on the nominal law; and the spread."""
    schedule = Schedule.of(stroke, body.setpoint_rate)
    period = schedule.period_ns / NS
    displacement = float(batch_cycle_displacements([stroke], law.nominal,
                                                   body.setpoint_rate)[0])
    cycles = evaluate_metrics([stroke], laws, body.setpoint_rate)
    per_law = cycles.objective(objective)[0]
    travel = float(cycles.travel[0])
    nominal = {'speed': displacement / period, 'displacement': displacement / travel,
               'efficiency': float(per_law[0])}[objective]
    value = nominal if len(per_law) == 1 else float(np.quantile(per_law, QUANTILE))
    params = {'commands.min_length': limits.low, 'commands.max_length': limits.high,
              'commands.max_rate': limits.max_rate}
    margins = slack(schedule, params)
    peak = float(cycles.peak_force[0, 0])
    if limits.max_force is not None:
        margins['commands.max_force'] = limits.max_force - float(cycles.peak_force[0].max())
    out = {'value': value, 'stroke': stroke, 'gait': family.gait(stroke),
           'predicted': {'displacement_per_cycle': displacement, 'period': period,
                         'speed': displacement / period,
                         'displacement_per_travel': displacement / travel, 'travel': travel,
                         'efficiency': float(cycles.objective('efficiency')[0, 0]),
                         'peak_force': peak,
                         'dissipation': float(cycles.dissipation[0, 0])},
           'margins': margins}
    if len(per_law) > 1:
        out['robust'] = {'quantile': QUANTILE, 'laws': len(per_law),
                         'min': float(per_law.min()), 'low_quantile': value,
                         'median': float(np.median(per_law)), 'max': float(per_law.max()),
                         'nominal': float(per_law[0])}
    return out


def slack(schedule: Schedule, params: dict) -> dict:
    """Return how far inside each limit the setpoints stay (< 0: past it), in its unit."""
    lengths = np.asarray(schedule.lengths, dtype=float)
    return {'commands.min_length': float(lengths.min()) - params['commands.min_length'],
            'commands.max_length': params['commands.max_length'] - float(lengths.max()),
            'commands.max_rate': params['commands.max_rate'] - hardware.peak_rate(schedule)}


def _notes(family, body, z, objective, stroke, limits) -> list:
    """Say where the design sits on the edge of the search: a supremum, not a maximum."""
    notes = []
    speeds = [z[i] for i in _speed_coordinates(family, body)]
    slowest = min(speeds) < 1e-3 or stroke.period >= 0.99 * limits.max_period
    if objective != 'speed' and slowest:
        notes.append(f'the design runs at the slowest the search allows (period '
                     f'{stroke.period:.4g} s, --max-period {limits.max_period:g} s, or '
                     f'{fam.SLOWEST:g} of the fastest rate): the objective grows as the rate '
                     'falls, its supremum is the zero-rate limit and is not reached '
                     '(docs/design.md)')
    if objective == 'efficiency' and hasattr(stroke, 'legs'):
        start, end, _ = stroke.legs()
        if np.abs(end - start).max(axis=1).min() <= 1.05 * fam.SMALLEST * limits.width:
            notes.append(f'the design sits on the floor of the search ({fam.SMALLEST:g} of the '
                         'length box per leg): efficiency rises as the stroke shrinks, its '
                         'supremum is at zero amplitude and is not reached (docs/design.md)')
    return notes


def _best(found: dict, names) -> Optional[str]:
    ranked = [(found[n]['value'], n) for n in names if n in found and 'value' in found[n]]
    return max(ranked)[1] if ranked else None


def _baseline(found, paper) -> dict:
    if paper is None:
        return {'family': None, 'value': None,
                'why': 'no family of the paper fits this body within these limits'}
    return {'family': paper, 'value': found[paper]['value'], 'gait': found[paper]['gait'],
            'predicted': found[paper]['predicted']}


def _summary(found) -> dict:
    return {name: ({'value': r['value'], 'evaluations': r['evaluations']} if 'value' in r
                   else {'skipped': r['skipped']}) for name, r in found.items()}
