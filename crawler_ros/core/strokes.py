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
Strokes: periodic histories of the segment lengths l_i(t), as plain objects.

Every stroke gives the lengths and their rates at any time t (periodic), its period,
its parameters, and its kinks: the times in one period where the history is not smooth
or must be hit exactly (vertices of a polygon, the peak of a breather). Sampling a stroke
at its kinks plus a uniform grid gives the setpoints; a piecewise-linear stroke sampled so
is reproduced exactly.
"""

from dataclasses import dataclass, field
import math
from typing import Any, Dict, List, Tuple

import numpy as np

from .arrays import FloatArray, FloatOrArray


def _check(condition: bool, message: str):
    if not condition:
        raise ValueError(message)


def _finite(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f'{name} must be a finite number, got {value!r}')
    return float(value)


def _positive(name: str, value) -> float:
    value = _finite(name, value)
    _check(value > 0.0, f'{name} must be > 0, got {value!r}')
    return value


def _segments(value) -> int:
    _check(isinstance(value, int) and not isinstance(value, bool) and value >= 1,
           f'body.segments must be an integer >= 1, got {value!r}')
    return value


class Stroke:
    """Base of all strokes: subclasses define period, n_segments, _lengths, _rates, kinks."""

    kind = 'stroke'
    piecewise_linear = False

    def phase(self, t: FloatOrArray) -> FloatOrArray:
        """Time t [s] folded into one period [0, T)."""
        return np.mod(np.asarray(t, dtype=float), self.period)

    def lengths(self, t: FloatOrArray) -> FloatArray:
        """Segment lengths l_i [m] at time t: shape (N,) for scalar t, (len(t), N) else."""
        return self._lengths(self.phase(t))

    def rates(self, t: FloatOrArray) -> FloatArray:
        """Right derivatives dl_i/dt [m/s] at time t, same shapes as lengths()."""
        return self._rates(self.phase(t))

    def reference_lengths(self) -> FloatArray:
        """Segment lengths l_i [m] at t = 0, shape (N,)."""
        return self.lengths(0.0)

    def describe(self) -> Dict[str, Any]:
        """JSON-ready description: type, parameters, period, segments, kinks."""
        return {'type': self.kind, 'period': self.period, 'segments': self.n_segments,
                **self.parameters(), 'kinks': [float(k) for k in self.kinks()]}

    def sample_times(self, rate: float, cycles: int = 1) -> FloatArray:
        """
        Setpoint times [s] over `cycles` periods: a grid of ~rate per second plus the kinks.

        Each period holds round(period * rate) equal steps (at least one), so cycle
        boundaries are samples; the kinks are added so polygons and peaks are exact.
        """
        _positive('gait.rate', rate)
        steps = max(1, int(round(self.period * rate)))
        one = np.union1d(np.linspace(0.0, self.period, steps + 1)[:-1], self.kinks())
        offsets = self.period * np.arange(cycles)
        times = (offsets[:, None] + one[None, :]).ravel()
        return np.append(times, cycles * self.period)

    def _check_positive(self, sample_times: np.ndarray):
        lengths = self._lengths(np.asarray(sample_times))
        _check(bool(np.all(lengths > 0.0)),
               f'{self.kind}: a segment length becomes non-positive (2.3), '
               f'min {float(np.min(lengths))!r}')


def _sin2(t, period):
    return np.sin(np.pi * t / period) ** 2


def _sin2_rate(t, period):
    return (np.pi / period) * np.sin(2.0 * np.pi * t / period)


@dataclass(frozen=True)
class Breathing(Stroke):
    """Section 3.1: l(t) = L + delta sin^2(pi t / T), N segments scaling together (3.2)."""

    length: float
    delta: float
    period: float
    n_segments: int = 1
    kind = 'breathing'

    def __post_init__(self):
        _positive('body.length', self.length)
        _finite('gait.amplitude', self.delta)
        _positive('gait.period', self.period)
        _segments(self.n_segments)
        _check(self.delta != 0.0, 'gait.amplitude (delta) must be non-zero')
        _check(self.length + self.delta > 0.0,
               f'breathing: L + delta must be > 0 (2.3), got L={self.length!r}, '
               f'delta={self.delta!r}')

    def _lengths(self, t):
        total = self.length + self.delta * _sin2(t, self.period)
        return np.multiply.outer(total / self.n_segments, np.ones(self.n_segments))

    def _rates(self, t):
        rate = self.delta * _sin2_rate(t, self.period)
        return np.multiply.outer(rate / self.n_segments, np.ones(self.n_segments))

    def kinks(self) -> FloatArray:
        """Kink times [s]: the rest shape 0 and the peak T/2."""
        return np.array([0.0, 0.5 * self.period])

    def parameters(self) -> Dict[str, float]:
        """Length L and amplitude delta [m]."""
        return {'length': self.length, 'delta': self.delta}


@dataclass(frozen=True)
class ConstantLength(Stroke):
    """Section 3.2: two segments, l_1 = L_1 + delta sin^2(pi t/T), l_2 = L - l_1 (3.18)."""

    length: float
    delta: float
    period: float
    first_fraction: float = 0.5
    n_segments = 2
    kind = 'constant_length'

    def __post_init__(self):
        _positive('body.length', self.length)
        _finite('gait.amplitude', self.delta)
        _positive('gait.period', self.period)
        _finite('gait.segment_fraction', self.first_fraction)
        _check(0.0 < self.first_fraction < 1.0,
               f'gait.segment_fraction must be in (0, 1), got {self.first_fraction!r}')
        _check(self.delta != 0.0, 'gait.amplitude (delta) must be non-zero')
        first = self.first_fraction * self.length
        _check(0.0 < first + self.delta < self.length,
               f'constant_length: L_1 + delta must be in (0, L) (2.3), got '
               f'L_1={first!r}, delta={self.delta!r}, L={self.length!r}')

    def _lengths(self, t):
        first = self.first_fraction * self.length + self.delta * _sin2(t, self.period)
        return np.stack([first, self.length - first], axis=-1)

    def _rates(self, t):
        rate = self.delta * _sin2_rate(t, self.period)
        return np.stack([rate, -rate], axis=-1)

    def kinks(self) -> FloatArray:
        """Kink times [s]: the rest shape 0 and the peak T/2."""
        return np.array([0.0, 0.5 * self.period])

    def parameters(self) -> Dict[str, float]:
        """Length L, amplitude delta [m] and the first segment's fraction L_1/L."""
        return {'length': self.length, 'delta': self.delta,
                'segment_fraction': self.first_fraction}


def _shape_points(kind: str, vertices) -> np.ndarray:
    """Check K >= 2 shapes of N >= 1 positive, finite lengths; return them as (K, N)."""
    points = np.asarray(vertices, dtype=float)
    _check(points.ndim == 2 and points.shape[0] >= 2 and points.shape[1] >= 1,
           f'{kind}: vertices must be K >= 2 shapes of N >= 1 lengths')
    _check(bool(np.all(np.isfinite(points))), f'{kind}: vertices must be finite')
    _check(bool(np.all(points > 0.0)), f'{kind}: every vertex length must be > 0 (2.3)')
    return points


class _Legs:
    """A closed chain of straight legs in shape space: `_points` (K + 1, N), `_times` (K + 1,)."""

    piecewise_linear = True

    def _close(self, points: np.ndarray, times: np.ndarray):
        object.__setattr__(self, 'vertices', tuple(tuple(p) for p in points.tolist()))
        object.__setattr__(self, '_points', np.vstack([points, points[:1]]))
        object.__setattr__(self, '_times', times)

    @property
    def n_segments(self) -> int:
        """Count N of segments: the length of a vertex."""
        return len(self.vertices[0])

    def _leg(self, t):
        return np.clip(np.searchsorted(self._times, t, side='right') - 1,
                       0, len(self.vertices) - 1)

    def _lengths(self, t):
        leg = self._leg(t)
        t0, t1 = self._times[leg], self._times[leg + 1]
        w = ((t - t0) / (t1 - t0))[..., None]
        return (1.0 - w) * self._points[leg] + w * self._points[leg + 1]

    def _rates(self, t):
        leg = self._leg(t)
        dt = (self._times[leg + 1] - self._times[leg])[..., None]
        return (self._points[leg + 1] - self._points[leg]) / dt

    def kinks(self) -> FloatArray:
        """Kink times [s]: the vertices' times in one period."""
        return self._times[:-1].copy()

    def legs(self) -> Tuple[FloatArray, FloatArray, FloatArray]:
        """Return the K legs: start shapes (K, N), end shapes (K, N) [m], durations (K,) [s]."""
        return self._points[:-1], self._points[1:], np.diff(self._times)


@dataclass(frozen=True)
class Polygon(_Legs, Stroke):
    """
    A closed polygon in shape space, its legs run at one constant speed.

    `vertices` is a sequence of K >= 2 shapes (l_1..l_N); the path closes back to the
    first. Leg durations are proportional to their Euclidean length in shape space.
    """

    vertices: tuple
    period: float
    kind: str = 'polygon'
    params: dict = field(default_factory=dict, compare=False)

    def __post_init__(self):
        _positive('gait.period', self.period)
        points = _shape_points(self.kind, self.vertices)
        legs = np.linalg.norm(np.diff(np.vstack([points, points[:1]]), axis=0), axis=1)
        _check(bool(np.all(legs > 0.0)), f'{self.kind}: consecutive vertices must differ')
        times = np.concatenate([[0.0], np.cumsum(legs)]) * (self.period / legs.sum())
        times[-1] = self.period
        self._close(points, times)

    def parameters(self) -> Dict[str, Any]:
        """Parameters it was built from, else its vertices [m]."""
        return dict(self.params) or {'vertices': [list(v) for v in self.vertices]}


@dataclass(frozen=True)
class Loop(_Legs, Stroke):
    """
    The general stroke: a closed loop of K >= 2 shapes, each leg run in its own time.

    Leg k goes straight from vertices[k] to vertices[k + 1] (the last back to the first)
    in durations[k] seconds, every length at a constant rate: extension and contraction
    may run at different rates. The period is the sum of the durations. Sampled at its
    kinks (the vertices) it is integrated exactly.
    """

    vertices: tuple
    durations: tuple
    kind = 'loop'

    def __post_init__(self):
        points = _shape_points(self.kind, self.vertices)
        durations = np.asarray(self.durations, dtype=float)
        _check(durations.shape == (len(points),),
               f'loop: gait.leg_durations must hold one duration per vertex (K = '
               f'{len(points)}), got {durations.size}')
        _check(bool(np.all(np.isfinite(durations)) and np.all(durations > 0.0)),
               'loop: every leg duration (gait.leg_durations) must be finite and > 0 s')
        _check(bool(np.all(np.any(np.roll(points, -1, axis=0) != points, axis=1))),
               'loop: consecutive vertices must differ')
        object.__setattr__(self, 'durations', tuple(durations.tolist()))
        self._close(points, np.concatenate([[0.0], np.cumsum(durations)]))

    @property
    def period(self) -> float:
        """Period T [s]: the sum of the leg durations."""
        return float(self._times[-1])

    def parameters(self) -> Dict[str, List]:
        """Vertices [m] and leg durations [s]."""
        return {'vertices': [list(v) for v in self.vertices],
                'durations': list(self.durations)}


def composite_stride(delta: float, lam: float, h: float, period: float) -> Polygon:
    """Section 3.3: A=(lam+delta, lam), B=(lam, lam+delta), C=h B, D=h A, run A-B-C-D-A."""
    delta = _positive('gait.stride_delta', delta)
    lam = _positive('gait.stride_lambda', lam)
    h = _finite('gait.stride_h', h)
    _check(h > 1.0, f'gait.stride_h must be > 1, got {h!r}')
    a, b = (lam + delta, lam), (lam, lam + delta)
    vertices = (a, b, (h * b[0], h * b[1]), (h * a[0], h * a[1]))
    return Polygon(vertices, period, kind='composite_stride',
                   params={'delta': delta, 'lambda': lam, 'h': h})


@dataclass(frozen=True)
class SquareWave(Stroke):
    """
    Section 4: a square wave of strain epsilon and width delta travelling at speed c.

    The wave covers X in [c t - delta, c t] (clipped to [0, L]); the period is
    (L + delta)/c (4.1). On N segments a segment's strain is epsilon times its covered
    fraction, so lengths are piecewise linear with kinks where a wave edge crosses a
    segment boundary; N large is the continuum of the paper.
    """

    length: float
    epsilon: float
    width: float
    speed: float
    n_segments: int = 1
    kind = 'square_wave'
    piecewise_linear = True

    def __post_init__(self):
        _positive('body.length', self.length)
        _finite('gait.wave_epsilon', self.epsilon)
        _positive('gait.wave_width', self.width)
        _positive('gait.wave_speed', self.speed)
        _segments(self.n_segments)
        _check(self.epsilon > -1.0 and self.epsilon != 0.0,
               f'gait.wave_epsilon must be > -1 and != 0, got {self.epsilon!r}')
        _check(self.width < self.length,
               f'square_wave: wave width delta must be < L, got delta={self.width!r}, '
               f'L={self.length!r}')
        object.__setattr__(self, '_edges',
                           np.linspace(0.0, self.length, self.n_segments + 1))

    @property
    def period(self) -> float:
        """Period (L + delta)/c [s] (4.1)."""
        return (self.length + self.width) / self.speed

    def _lengths(self, t):
        front = self.speed * np.asarray(t)[..., None]
        low, high = self._edges[:-1], self._edges[1:]
        # in place, two (times, N) arrays instead of six: at N = 1000 over a cycle each is
        # 11 MB, and fresh ones fault their pages in (a first call took 50 to 96 ms, not 12)
        covered = np.minimum(high, front)
        covered -= np.maximum(low, front - self.width)
        np.maximum(covered, 0.0, out=covered)
        covered *= self.epsilon
        covered += high - low
        return covered

    def _rates(self, t):
        front = self.speed * np.asarray(t)[..., None]
        low, high = self._edges[:-1], self._edges[1:]
        rear = front - self.width
        inside = (front >= low) & (front < high)
        leaving = (rear >= low) & (rear < high)
        return self.epsilon * self.speed * (inside.astype(float) - leaving)

    def kinks(self) -> FloatArray:
        """Kink times [s]: a wave edge crosses a segment boundary."""
        edge_times = np.concatenate([self._edges, self._edges + self.width]) / self.speed
        return np.unique(edge_times[edge_times < self.period])

    def parameters(self) -> Dict[str, float]:
        """Length L [m], strain epsilon [1], width delta [m] and speed c [m/s]."""
        return {'length': self.length, 'epsilon': self.epsilon, 'width': self.width,
                'speed': self.speed}


@dataclass(frozen=True)
class PeristalticWave(Stroke):
    """
    A sinusoidal wave: l_i = (L/N)(1 + epsilon sin^2(pi (c t - X_i)/lambda)).

    X_i is the midpoint of segment i, lambda the wavelength; the period is lambda/c.
    No closed form in the paper: it is compared with exact simulation only.
    """

    length: float
    epsilon: float
    wavelength: float
    speed: float
    n_segments: int = 1
    kind = 'peristaltic_wave'

    def __post_init__(self):
        _positive('body.length', self.length)
        _finite('gait.wave_epsilon', self.epsilon)
        _positive('gait.wave_width', self.wavelength)
        _positive('gait.wave_speed', self.speed)
        _segments(self.n_segments)
        _check(self.epsilon > -1.0 and self.epsilon != 0.0,
               f'gait.wave_epsilon must be > -1 and != 0, got {self.epsilon!r}')
        mids = (np.arange(self.n_segments) + 0.5) * (self.length / self.n_segments)
        object.__setattr__(self, '_mids', mids)

    @property
    def period(self) -> float:
        """Period lambda/c [s]."""
        return self.wavelength / self.speed

    def _argument(self, t):
        return np.pi * (self.speed * np.asarray(t)[..., None] - self._mids) / self.wavelength

    def _lengths(self, t):
        return (self.length / self.n_segments) * (
            1.0 + self.epsilon * np.sin(self._argument(t)) ** 2)

    def _rates(self, t):
        return (self.length / self.n_segments) * self.epsilon * (
            np.pi * self.speed / self.wavelength) * np.sin(2.0 * self._argument(t))

    def kinks(self) -> FloatArray:
        """Kink times [s]: only 0 (the history is smooth)."""
        return np.array([0.0])

    def parameters(self) -> Dict[str, float]:
        """Length L [m], strain epsilon [1], wavelength lambda [m] and speed c [m/s]."""
        return {'length': self.length, 'epsilon': self.epsilon,
                'wavelength': self.wavelength, 'speed': self.speed}
