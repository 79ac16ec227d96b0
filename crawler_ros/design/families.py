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
The stroke families a designer searches, each a map from the unit cube to strokes.

Every family takes a point z of [0, 1]^d and builds a stroke that is inside the limits by
construction: lengths in the box [low, high] and every segment's rate at most `rate`
(the fastest the hardware allows, a hair below it: `Limits.rate`). The last coordinate of
a family, or one per leg of the loop, is a speed fraction s in [SLOWEST, 1], log-uniform:
the stroke runs at s times the fastest rate its shape allows. A point that builds no
stroke (a zero amplitude, a shape the family cannot reach in the box) gives None.

Low-order parametrisations: a vertex of a polygon or a loop is N free lengths up to
FREE_SEGMENTS segments, beyond that CONTROLS lengths along the body joined linearly
(a smooth shape change), so the search stays at about 20 dimensions at any N.
"""

from dataclasses import dataclass
import math
from typing import Any, Dict, Optional, Sequence, Tuple

from crawler_ros.core import strokes
from crawler_ros.core.arrays import FloatArray
import numpy as np
import numpy.typing as npt

# The slowest a designed stroke runs, as a fraction of the fastest its shape allows.
SLOWEST = 1e-3
# A leg or an amplitude below this fraction of the box is no stroke (the search's floor).
SMALLEST = 1e-2
FREE_SEGMENTS = 6
CONTROLS = 4
PAPER = ('breathing', 'constant_length', 'composite_stride', 'square_wave')
FAMILIES = PAPER + ('peristaltic_wave', 'polygon', 'loop')
# A population of P points: the family's values by name (P,), periods [s] (P,), valid (P,)
Values = Dict[str, FloatArray]
Parameters = Tuple[Values, FloatArray, npt.NDArray[np.bool_]]
# Vertices (P, K, N) [m], leg durations (P, K) [s], valid (P,)
Legs = Tuple[FloatArray, FloatArray, npt.NDArray[np.bool_]]


@dataclass(frozen=True)
class Body:
    """The robot: N segments, reference length L [m], setpoints per second."""

    segments: int
    length: float
    setpoint_rate: float = 200.0


@dataclass(frozen=True)
class Limits:
    """
    The design box: segment lengths in [low, high] [m], rates up to `rate` [m/s].

    `rate` is the hardware's max_rate times (1 - RATE_MARGIN): the setpoints' stamps are
    whole nanoseconds, and a secant between rounded stamps may exceed a leg's own rate by
    about 1e-7 of it. max_force [N] is None for no limit. `assumed` names the limits that
    were unset and took the designer's defaults. max_period [s]: the longest cycle the
    search considers (the slowest objectives improve without end as the rate falls).
    """

    low: float
    high: float
    max_rate: float
    max_force: Optional[float] = None
    assumed: Tuple[str, ...] = ()
    max_period: float = 60.0

    @property
    def rate(self) -> float:
        """Fastest segment rate [m/s] a designed stroke may run: max_rate less the margin."""
        return self.max_rate * (1.0 - RATE_MARGIN)

    @property
    def width(self) -> float:
        """Width high - low [m] of the length box."""
        return self.high - self.low


RATE_MARGIN = 1e-6


def _between(z: float, low: float, high: float) -> float:
    return low + float(np.clip(z, 0.0, 1.0)) * (high - low)


class Family:
    """A family: its name, the dimension of its cube at a body, and the map to a stroke."""

    name = 'family'
    legs = False    # a LegFamily: its population is built and integrated leg by leg
    budget = 150    # evaluations per dimension of a restart (search.maximise)

    def dimension(self, body: Body) -> int:
        """Return d, the dimension of the family's cube [0, 1]^d at `body`."""
        raise NotImplementedError

    def applies(self, body: Body, limits: Limits) -> Optional[str]:
        """Return why the family cannot serve this body in this box, or None."""
        return None

    def stroke(self, z: FloatArray, body: Body, limits: Limits) -> Optional[strokes.Stroke]:
        """Return the stroke of point z (d,) of the cube, inside the limits; None if none."""
        raise NotImplementedError

    def gait(self, stroke: strokes.Stroke) -> Dict[str, Any]:
        """Return the gait.* parameters that build `stroke` (params.build_stroke)."""
        raise NotImplementedError


def _reference_inside(body: Body, limits: Limits) -> Optional[str]:
    share = body.length / body.segments
    if not limits.low <= share <= limits.high:
        return (f'its shapes start from L/N = {share!r} m, outside the length limits '
                f'[{limits.low!r}, {limits.high!r}] m')
    return None


class SmoothFamily(Family):
    """
    A family of smooth strokes. The search sees each on PHASES samples of its cycle.

    A population is built at once as PHASES straight legs per stroke (its lengths at
    PHASES evenly spaced phases, the kinks 0 and T/2 among them): an estimate within
    about (pi / PHASES)^2 / 12 of the schedule's value, which the final evaluation takes
    at every setpoint instead.
    """

    legs = True

    def parameters(self, z: FloatArray, body: Body, limits: Limits) -> Parameters:
        """Return the family's values as arrays (P,), the periods (P,) and valid (P,)."""
        raise NotImplementedError

    def profile(self, values: Values, phases: FloatArray, body: Body) -> FloatArray:
        """Return the lengths (P, n, N) [m] at phases (n,) in [0, 1) of the period."""
        raise NotImplementedError

    def make(self, values: Dict[str, float], body: Body) -> strokes.Stroke:
        """Return the stroke of one point's values."""
        raise NotImplementedError

    def population(self, z: FloatArray, body: Body, limits: Limits) -> Legs:
        """Return each point's stroke as PHASES legs: lengths (P, PHASES, N) [m], durations."""
        values, period, valid = self.parameters(np.clip(z, 0.0, 1.0), body, limits)
        points = self.profile(values, np.arange(PHASES) / PHASES, body)
        return points, np.repeat(period[:, None] / PHASES, PHASES, axis=1), valid

    def stroke(self, z: FloatArray, body: Body, limits: Limits) -> Optional[strokes.Stroke]:
        """Return the stroke of point z, or None if it builds none."""
        values, _, valid = self.parameters(np.clip(np.atleast_2d(z), 0.0, 1.0), body, limits)
        if not valid[0]:
            return None
        return self.make({k: float(v[0]) for k, v in values.items()}, body)


PHASES = 96


class Breathing(SmoothFamily):
    """Section 3.1: l = L + delta sin^2(pi t / T), every segment alike (3.2)."""

    name = 'breathing'

    def dimension(self, body: Body) -> int:
        """Return 2: the amplitude delta and the speed fraction s."""
        return 2

    def applies(self, body: Body, limits: Limits) -> Optional[str]:
        """Return why not: the reference shape L/N outside the length limits, else None."""
        return _reference_inside(body, limits)

    def parameters(self, z: FloatArray, body: Body, limits: Limits) -> Parameters:
        """Return delta [m] and the period T [s] of each point; valid where delta is not tiny."""
        n, length = body.segments, body.length
        delta = n * limits.low - length + z[:, 0] * n * limits.width
        # the peak rate of a segment, pi |delta| / (N T) (3.2), at s of the fastest
        period = math.pi * np.abs(delta) / (n * limits.rate * speed_fractions(z[:, 1]))
        return {'delta': delta, 'period': period}, period, (
            np.abs(delta) >= SMALLEST * n * limits.width)

    def profile(self, values: Values, phases: FloatArray, body: Body) -> FloatArray:
        """Return the lengths (P, n, N) [m]: L + delta sin^2(pi phase), shared by the N."""
        total = body.length + values['delta'][:, None] * np.sin(np.pi * phases) ** 2
        return np.repeat(total[:, :, None] / body.segments, body.segments, axis=2)

    def make(self, values: Dict[str, float], body: Body) -> strokes.Breathing:
        """Return the breather of delta and T."""
        return strokes.Breathing(body.length, values['delta'], values['period'],
                                 body.segments)

    def gait(self, stroke: strokes.Stroke) -> Dict[str, Any]:
        """Return gait.type breathing with its amplitude [m] and period [s]."""
        return {'gait.type': 'breathing', 'gait.amplitude': stroke.delta,
                'gait.period': stroke.period}


class ConstantLength(SmoothFamily):
    """Section 3.2: l_1 = L_1 + delta sin^2(pi t / T), l_2 = L - l_1 (N = 2)."""

    name = 'constant_length'

    def dimension(self, body: Body) -> int:
        """Return 3: the first segment's rest and peak lengths, and s."""
        return 3

    def applies(self, body: Body, limits: Limits) -> Optional[str]:
        """Return why not: N != 2, or no first length keeps both inside, else None."""
        if body.segments != 2:
            return 'it needs body.segments = 2'
        low, high = self._range(body, limits)
        if not high > low:
            return 'no first-segment length keeps both segments within the length limits'
        return None

    @staticmethod
    def _range(body, limits):
        return (max(limits.low, body.length - limits.high),
                min(limits.high, body.length - limits.low))

    def parameters(self, z: FloatArray, body: Body, limits: Limits) -> Parameters:
        """Return L_1 [m], delta [m] and T [s] of each point; valid where delta is not tiny."""
        low, high = self._range(body, limits)
        first, last = low + z[:, 0] * (high - low), low + z[:, 1] * (high - low)
        delta = last - first
        period = math.pi * np.abs(delta) / (limits.rate * speed_fractions(z[:, 2]))
        valid = (np.abs(delta) >= SMALLEST * limits.width) & (first > 0.0) & (
            first < body.length)
        return {'first': first, 'delta': delta, 'period': period}, period, valid

    def profile(self, values: Values, phases: FloatArray, body: Body) -> FloatArray:
        """Return the lengths (P, n, 2) [m]: l_1 = L_1 + delta sin^2(pi phase), l_2 = L - l_1."""
        first = values['first'][:, None] + values['delta'][:, None] * np.sin(
            np.pi * phases) ** 2
        return np.stack([first, body.length - first], axis=2)

    def make(self, values: Dict[str, float], body: Body) -> strokes.ConstantLength:
        """Return the constant-length crawler of L_1, delta and T."""
        return strokes.ConstantLength(body.length, values['delta'], values['period'],
                                      values['first'] / body.length)

    def gait(self, stroke: strokes.Stroke) -> Dict[str, Any]:
        """Return gait.type constant_length with amplitude [m], period [s] and L_1/L."""
        return {'gait.type': 'constant_length', 'gait.amplitude': stroke.delta,
                'gait.period': stroke.period, 'gait.segment_fraction': stroke.first_fraction}


class SquareWave(Family):
    """Section 4: a square wave of strain epsilon, width delta, speed c along the body."""

    name = 'square_wave'

    def dimension(self, body: Body) -> int:
        """Return 3: the width delta, the strain epsilon and s."""
        return 3

    def applies(self, body: Body, limits: Limits) -> Optional[str]:
        """Return why not: the reference shape L/N outside the length limits, else None."""
        return _reference_inside(body, limits)

    def stroke(self, z: FloatArray, body: Body, limits: Limits) -> Optional[strokes.SquareWave]:
        """Return the wave of point z, aligned to whole nanoseconds; None if none."""
        share = body.length / body.segments
        width = _between(z[0], 0.0, body.length)
        if not SMALLEST * body.length < width < body.length:
            return None
        # a segment is at most min(delta, L/N) covered: its length L/N + epsilon covered
        covered = min(width, share)
        low = max((limits.low - share) / covered, -1.0 + SMALLEST)
        epsilon = _between(z[1], low, (limits.high - share) / covered)
        if abs(epsilon) * covered < SMALLEST * limits.width:
            return None
        # a covered fraction moves at c: the segment's rate is epsilon c
        speed = limits.rate * speed_fractions(z[2]) / abs(epsilon)
        return aligned_wave(strokes.SquareWave(body.length, epsilon, width, speed,
                                               body.segments), body.setpoint_rate)

    def gait(self, stroke: strokes.Stroke) -> Dict[str, Any]:
        """Return gait.type square_wave with epsilon [1], width [m] and speed [m/s]."""
        return {'gait.type': 'square_wave', 'gait.wave_epsilon': stroke.epsilon,
                'gait.wave_width': stroke.width, 'gait.wave_speed': stroke.speed}


class PeristalticWave(SmoothFamily):
    """l_i = (L/N)(1 + epsilon sin^2(pi (c t - X_i) / lambda)): a smooth travelling wave."""

    name = 'peristaltic_wave'

    def dimension(self, body: Body) -> int:
        """Return 3: the strain epsilon, the wavelength lambda and s."""
        return 3

    def applies(self, body: Body, limits: Limits) -> Optional[str]:
        """Return why not: the reference shape L/N outside the length limits, else None."""
        return _reference_inside(body, limits)

    def parameters(self, z: FloatArray, body: Body, limits: Limits) -> Parameters:
        """Return epsilon [1], lambda [m] and c [m/s] of each point, T = lambda/c [s]."""
        share = body.length / body.segments
        low = max(limits.low / share - 1.0, -1.0 + SMALLEST)
        epsilon = low + z[:, 0] * (limits.high / share - 1.0 - low)
        # wavelengths from two segments to four bodies, log-uniform
        shortest, longest = 2.0 * share, 4.0 * body.length
        wavelength = shortest * (longest / shortest) ** z[:, 1]
        valid = np.abs(epsilon) * share >= SMALLEST * limits.width
        # the peak rate (L/N) |epsilon| pi c / lambda
        with np.errstate(divide='ignore'):
            speed = (limits.rate * speed_fractions(z[:, 2]) * wavelength
                     / (share * np.abs(epsilon) * math.pi))
        return ({'epsilon': epsilon, 'wavelength': wavelength, 'speed': speed},
                wavelength / speed, valid)

    def profile(self, values: Values, phases: FloatArray, body: Body) -> FloatArray:
        """Return the lengths (P, n, N) [m]: (L/N)(1 + epsilon sin^2(pi (phase - X_i/lambda)))."""
        middles = (np.arange(body.segments) + 0.5) * (body.length / body.segments)
        # c t = phase lambda: the argument pi (c t - X_i) / lambda
        argument = np.pi * (phases[None, :, None]
                            - middles[None, None, :] / values['wavelength'][:, None, None])
        return (body.length / body.segments) * (
            1.0 + values['epsilon'][:, None, None] * np.sin(argument) ** 2)

    def make(self, values: Dict[str, float], body: Body) -> strokes.PeristalticWave:
        """Return the wave of epsilon, lambda and c."""
        return strokes.PeristalticWave(body.length, values['epsilon'], values['wavelength'],
                                       values['speed'], body.segments)

    def gait(self, stroke: strokes.Stroke) -> Dict[str, Any]:
        """Return gait.type peristaltic_wave with epsilon [1], wavelength [m], speed [m/s]."""
        return {'gait.type': 'peristaltic_wave', 'gait.wave_epsilon': stroke.epsilon,
                'gait.wave_width': stroke.wavelength, 'gait.wave_speed': stroke.speed}


def _polygon_durations(points: FloatArray, rate: FloatArray) -> FloatArray:
    """
    Return leg durations (P, K) [s] of polygons (P, K, N), each at one Euclidean speed.

    The least period whose every segment rate is at most rate (P,): on leg k segment i
    moves at |dl_ik| (total / T) / norm_k.
    """
    steps = np.roll(points, -1, axis=1) - points
    norms = np.linalg.norm(steps, axis=2)
    with np.errstate(divide='ignore', invalid='ignore'):
        ratio = np.abs(steps).max(axis=2) / norms
        fastest = np.where(norms > 0.0, ratio, 0.0).max(axis=1)
        period = fastest * norms.sum(axis=1) / rate
        return norms * (period / norms.sum(axis=1))[:, None]


def corners(segments: int) -> int:
    """Return the vertices K of a designed polygon or loop: 2 for one segment, else 4."""
    return 2 if segments == 1 else 4


def shape_dimension(segments: int) -> int:
    """Return the coordinates of one vertex: N free lengths, or CONTROLS along the body."""
    return segments if segments <= FREE_SEGMENTS else CONTROLS


def shapes(z: np.ndarray, segments: int, limits: Limits) -> np.ndarray:
    """Return lengths (..., N) [m] in the box from z (..., shape_dimension(N)) in [0, 1]."""
    z = np.clip(np.asarray(z, dtype=float), 0.0, 1.0)
    if segments > FREE_SEGMENTS:
        # CONTROLS values at evenly spaced segments, joined linearly along the body
        where = np.linspace(0.0, segments - 1.0, CONTROLS)
        weights = np.array([np.interp(np.arange(segments), where, row)
                            for row in np.eye(CONTROLS)])
        z = z @ weights
    return limits.low + z * limits.width


def speed_fractions(z: npt.ArrayLike) -> FloatArray:
    """Return s in [SLOWEST, 1], log-uniform in z in [0, 1] (z = 1: full rate)."""
    return SLOWEST ** (1.0 - np.clip(z, 0.0, 1.0))


def _distinct(points: np.ndarray, limits: Limits) -> np.ndarray:
    """Tell, per polygon (P, K, N), whether every leg moves a segment by SMALLEST of the box."""
    steps = np.abs(np.roll(points, -1, axis=1) - points).max(axis=2)
    return np.all(steps >= SMALLEST * limits.width, axis=1)


class LegFamily(Family):
    """A family of polygons or loops: a population is built at once, as arrays of legs."""

    legs = True

    def population(self, z: FloatArray, body: Body, limits: Limits) -> Legs:
        """Return vertices (P, K, N) [m], leg durations (P, K) [s], valid (P,) of points z."""
        raise NotImplementedError

    def build(self, points: FloatArray, durations: FloatArray, body: Body) -> strokes.Stroke:
        """Return the stroke of one point's vertices (K, N) [m] and leg durations (K,) [s]."""
        raise NotImplementedError

    def stroke(self, z: FloatArray, body: Body, limits: Limits) -> Optional[strokes.Stroke]:
        """Return the stroke of point z, or None if it builds none."""
        points, durations, valid = self.population(np.atleast_2d(z), body, limits)
        return self.build(points[0], durations[0], body) if valid[0] else None


class CompositeStride(LegFamily):
    """Section 3.3: A = (lam + delta, lam), B = (lam, lam + delta), C = h B, D = h A (N = 2)."""

    name = 'composite_stride'

    def dimension(self, body: Body) -> int:
        """Return 4: lam, delta, h and s."""
        return 4

    def applies(self, body: Body, limits: Limits) -> Optional[str]:
        """Return why not: N != 2, else None."""
        return None if body.segments == 2 else 'it needs body.segments = 2'

    def population(self, z: FloatArray, body: Body, limits: Limits) -> Legs:
        """Return the strides A-B-C-D of each point, at one Euclidean speed."""
        z = np.clip(z, 0.0, 1.0)
        lam = limits.low + z[:, 0] * limits.width
        delta = z[:, 1] * (limits.high - lam)
        h = 1.0 + z[:, 2] * (limits.high / (lam + delta) - 1.0)
        valid = (delta >= SMALLEST * limits.width) & (h - 1.0 >= SMALLEST)
        a, b = np.stack([lam + delta, lam], axis=1), np.stack([lam, lam + delta], axis=1)
        points = np.stack([a, b, h[:, None] * b, h[:, None] * a], axis=1)
        durations = _polygon_durations(points, limits.rate * speed_fractions(z[:, 3]))
        return points, durations, valid

    def build(self, points: FloatArray, durations: FloatArray, body: Body) -> strokes.Polygon:
        """Return the composite stride of vertices A, B, C (delta, lam, h) and the period."""
        lam, delta = points[1, 0], points[0, 0] - points[1, 0]
        return strokes.composite_stride(delta, lam, points[2, 0] / lam, float(durations.sum()))

    def gait(self, stroke: strokes.Stroke) -> Dict[str, Any]:
        """Return gait.type composite_stride with delta, lambda [m], h [1] and period [s]."""
        return {'gait.type': 'composite_stride', 'gait.stride_delta': stroke.params['delta'],
                'gait.stride_lambda': stroke.params['lambda'],
                'gait.stride_h': stroke.params['h'], 'gait.period': stroke.period}


class PolygonFamily(LegFamily):
    """A closed polygon of K shapes, its legs at one Euclidean speed (gait.type polygon)."""

    name = 'polygon'
    budget = 300    # cheap to evaluate, many dimensions

    def dimension(self, body: Body) -> int:
        """Return K vertices of N (or CONTROLS) coordinates each, and s."""
        return corners(body.segments) * shape_dimension(body.segments) + 1

    def population(self, z: FloatArray, body: Body, limits: Limits) -> Legs:
        """Return the polygons of the points, at one Euclidean speed each."""
        k, n = corners(body.segments), body.segments
        points = shapes(np.reshape(z[:, :-1], (len(z), k, -1)), n, limits)
        valid = _distinct(points, limits)
        durations = _polygon_durations(points, limits.rate * speed_fractions(z[:, -1]))
        return points, durations, valid

    def build(self, points: FloatArray, durations: FloatArray, body: Body) -> strokes.Polygon:
        """Return the polygon of the vertices, its period the durations' sum [s]."""
        return strokes.Polygon(points, float(durations.sum()))

    def gait(self, stroke: strokes.Stroke) -> Dict[str, Any]:
        """Return gait.type polygon with its vertices [m] (flat) and period [s]."""
        return {'gait.type': 'polygon', 'gait.vertices': _flat(stroke.vertices),
                'gait.period': stroke.period}


class LoopFamily(LegFamily):
    """The general stroke: K shapes, each leg at its own speed fraction (gait.type loop)."""

    name = 'loop'
    budget = 300

    def dimension(self, body: Body) -> int:
        """Return K vertices of N (or CONTROLS) coordinates and a speed fraction each."""
        return corners(body.segments) * (shape_dimension(body.segments) + 1)

    def population(self, z: FloatArray, body: Body, limits: Limits) -> Legs:
        """Return the loops of the points, each leg at its own speed fraction."""
        k, n = corners(body.segments), body.segments
        z = np.reshape(z, (len(z), k, -1))
        points = shapes(z[:, :, :-1], n, limits)
        valid = _distinct(points, limits)
        steps = np.abs(np.roll(points, -1, axis=1) - points).max(axis=2)
        # each leg takes the time its fastest segment needs at s_k of the rate
        durations = steps / (limits.rate * speed_fractions(z[:, :, -1]))
        return points, durations, valid

    def build(self, points: FloatArray, durations: FloatArray, body: Body) -> strokes.Loop:
        """Return the loop of the vertices, its durations aligned to whole nanoseconds."""
        return strokes.Loop(points, aligned(durations, body.setpoint_rate))

    def cube(self, stroke: strokes.Stroke, body: Body, limits: Limits,
             shape: Optional[FloatArray] = None) -> Optional[FloatArray]:
        """
        Return the point of this family's cube that builds polygon or loop `stroke`.

        shape: the vertices' coordinates (K, CONTROLS) where N > FREE_SEGMENTS (a
        polygon's own, the same map); None if it has not K vertices.
        """
        start, end, durations = stroke.legs()
        if len(start) != corners(body.segments):
            return None
        z = np.empty((len(start), shape_dimension(body.segments) + 1))
        if body.segments > FREE_SEGMENTS:
            if shape is None:
                return None
            z[:, :-1] = shape
        else:
            z[:, :-1] = (start - limits.low) / limits.width
        fraction = np.abs(end - start).max(axis=1) / durations / limits.rate
        z[:, -1] = 1.0 - np.log(np.clip(fraction, SLOWEST, 1.0)) / math.log(SLOWEST)
        return np.clip(z.ravel(), 0.0, 1.0)

    def gait(self, stroke: strokes.Stroke) -> Dict[str, Any]:
        """Return gait.type loop with vertices [m] (flat), leg durations and period [s]."""
        return {'gait.type': 'loop', 'gait.vertices': _flat(stroke.vertices),
                'gait.leg_durations': list(stroke.durations), 'gait.period': stroke.period}


def aligned(durations: npt.ArrayLike, setpoint_rate: float) -> FloatArray:
    """
    Return leg durations [s] of whole nanoseconds, none shorter, the last one a little longer.

    The schedule stamps setpoints in whole nanoseconds on a grid of round(T rate) steps
    per period T (Schedule.of): with T a multiple of that many nanoseconds every grid
    point and every kink is a whole nanosecond, and the secant rates between setpoints
    are the legs' own (a kink a few nanoseconds from a rounded grid point would make one
    up to tens of percent faster). Lengthening a leg only slows it.
    """
    ns = np.ceil(np.asarray(durations, dtype=float) * 1e9 - 1e-6).astype(np.int64)
    ns = np.maximum(ns, 1)
    for _ in range(8):
        total = int(ns.sum())
        steps = max(1, int(round(total * 1e-9 * setpoint_rate)))
        extra = -total % steps
        if extra == 0:
            break
        ns[-1] += extra
    return ns / 1e9


def aligned_wave(wave: strokes.SquareWave, setpoint_rate: float) -> strokes.SquareWave:
    """
    Return the square wave a little slower and narrower, its kinks on whole nanoseconds.

    Its kinks are where an edge crosses a segment boundary, at i L/(N c) and
    (i L/N + delta)/c: with L/(N c) and delta/c whole nanoseconds, and the period a
    multiple of the grid's steps, every setpoint stamp is exact (see aligned()).
    """
    crossing = math.ceil(wave.length / wave.n_segments / wave.speed * 1e9 - 1e-6)
    speed = wave.length / wave.n_segments / (crossing * 1e-9)
    width = max(1, int(wave.width / speed * 1e9))
    for _ in range(8):
        total = wave.n_segments * crossing + width
        steps = max(1, int(round(total * 1e-9 * setpoint_rate)))
        extra = total % steps
        if extra == 0:
            break
        width = width - extra if width > extra else width + steps - extra
    return strokes.SquareWave(wave.length, wave.epsilon, width * 1e-9 * speed, speed,
                              wave.n_segments)


def _flat(vertices: Sequence[Sequence[float]]) -> list:
    return [float(v) for shape in vertices for v in shape]


REGISTRY = {f.name: f for f in (Breathing(), ConstantLength(), CompositeStride(), SquareWave(),
                                PeristalticWave(), PolygonFamily(), LoopFamily())}
