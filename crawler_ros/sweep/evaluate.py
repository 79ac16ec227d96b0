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
The point evaluator: a chunk of points through the batch kernel, no engine in sight.

The in-process path and every Dask worker call the same `evaluate_chunk` on the same
chunk, so their results are the same to the last bit. A chunk's distinct strokes are
built and sampled once each (schedule.Schedule, as `crawler simulate` samples them);
every point's cycle is its stroke's setpoint intervals on its own law, in batch.step
calls of at most BLOCK lengths, summed in order as the simulator accumulates x1 (the
same bits as schedule.batch_cycle_displacements). Asked for the simulated regime, the
same interval steps of the square waves are classified as they come (core.wave_regime).
"""

from functools import cached_property
import os
import socket
import time
from typing import Dict, Iterable, Optional, Sequence, Tuple

from crawler_ros.core import params as schema
from crawler_ros.core.arrays import FloatArray, IndexArray
from crawler_ros.core.batch import step
from crawler_ros.core.friction import Friction
from crawler_ros.core.schedule import Schedule
from crawler_ros.core.strokes import Stroke
from crawler_ros.core.theory import predict
from crawler_ros.core.wave_regime import classify, WaveRegimes
from crawler_ros.sweep import grid
from crawler_ros.sweep import outputs as registry
from crawler_ros.sweep.spec import Spec
import numpy as np

# a cycle's n setpoint intervals: start and end lengths (n, N) [m], durations (n,) [s]
Intervals = Tuple[FloatArray, FloatArray, FloatArray]

BLOCK = 1 << 20     # lengths (8 MB) per batch.step call
FRICTION = ('friction.tau_minus', 'friction.tau_plus', 'friction.mu_minus', 'friction.mu_plus')
# the figures of core.metrics.CycleMetrics a sweep can store
METRICS = ('dissipation', 'efficiency', 'travel', 'stick_fraction', 'peak_force')


class Points:
    """
    Points to evaluate: distinct strokes, each point's stroke and law.

    strokes: the distinct strokes; owner: (P,) index into strokes of every point; laws:
    (P, 4) tau_minus, tau_plus, mu_minus, mu_plus; rates: setpoints per second of each
    stroke; classify: whether the cycles' integration also classifies the square waves
    (the regime outputs are asked for). Each quantity is computed when first asked for.
    """

    def __init__(self, strokes, owner, laws, rates, classify: bool = False):
        self.strokes = list(strokes)
        self.owner = np.asarray(owner, dtype=np.intp)
        self.laws = np.asarray(laws, dtype=float).reshape(len(self.owner), 4)
        self.rates = list(rates)
        self.classify = classify

    @cached_property
    def schedules(self) -> list:
        """Return each stroke's setpoint schedule."""
        return [Schedule.of(s, r) for s, r in zip(self.strokes, self.rates)]

    @cached_property
    def displacement(self) -> np.ndarray:
        """Return x1's displacement [m] over one cycle of every point."""
        return self._cycles[0]

    @cached_property
    def wave_regimes(self) -> WaveRegimes:
        """Return every point's simulated regime: regime -1 and shares 0.0 but square waves."""
        if self._cycles[1] is None:     # asked for without `classify`: integrate again
            self.classify = True
            del self.__dict__['_cycles']
        return self._cycles[1]

    @cached_property
    def square_wave(self) -> np.ndarray:
        """Return whether each point's stroke is a square wave (its regime is classified)."""
        return np.array([s.kind == 'square_wave' for s in self.strokes], dtype=bool)[self.owner]

    @cached_property
    def _cycles(self) -> tuple:
        """Return (displacement, WaveRegimes or None without `classify`) of every point."""
        regimes = _Regimes(self) if self.classify else None
        displacement = cycle_displacements(self.schedules, self.owner, self.laws, regimes)
        return displacement, None if regimes is None else regimes.result

    @cached_property
    def period(self) -> np.ndarray:
        """Return the period [s] of every point's stroke (as core.metrics gives it)."""
        periods = np.array([s.period for s in self.strokes], dtype=float)
        return periods[self.owner]

    @cached_property
    def metrics(self) -> dict:
        """Return core.metrics' figures of every point's cycle, {name: (P,) array}."""
        from crawler_ros.core.metrics import evaluate
        out = {name: np.empty(len(self.owner)) for name in METRICS}
        rates = np.array(self.rates)[self.owner]
        for rate in np.unique(rates).tolist():
            chosen = np.flatnonzero(rates == rate)
            figures = evaluate([self.strokes[k] for k in self.owner[chosen].tolist()],
                               self.laws[chosen], rate)
            for name in METRICS:
                out[name][chosen] = getattr(figures, name)
        return out

    @cached_property
    def predictions(self) -> list:
        """Return theory.predict of every point (the paper's closed form and regime)."""
        return [predict(self.strokes[k], Friction(*law))
                for k, law in zip(self.owner.tolist(), self.laws.tolist())]


def cycle_displacements(schedules: Sequence[Schedule], owner: IndexArray, laws: FloatArray,
                        observer: Optional['_Regimes'] = None) -> FloatArray:
    """
    Return the displacement [m] over one cycle of each point on its stroke and law.

    schedules: one Schedule per distinct stroke; owner: (P,) the schedule of each point;
    laws: (P, 4); observer: if given, observer.steps(points, steps) gets the (len(points),
    n) interval displacements [m] of every batch. Points whose strokes have the same N and
    number of intervals go through batch.step together, at most BLOCK lengths a call (a
    large body alone, its arrays not copied); each point's interval steps are summed in
    order (np.cumsum is a sequential sum; + 0.0 gives the simulator's +0.0 where every
    step is -0.0).
    """
    out = np.empty(len(owner))
    groups = {}
    for point, k in enumerate(owner.tolist()):
        groups.setdefault(schedules[k].lengths.shape, []).append(point)
    for (n, segments), points in groups.items():
        points = np.array(points, dtype=np.intp)
        per_call = max(1, BLOCK // (n * segments))
        buffers = _Buffers(min(per_call, len(points)) * n, segments)
        for lo in range(0, len(points), per_call):
            which = points[lo:lo + per_call]
            parts = [schedules[k].intervals for k in owner[which].tolist()]
            steps = step(*buffers.fill(parts, laws[which], n)).reshape(len(which), n)
            out[which] = np.cumsum(steps, axis=1)[:, -1] + 0.0
            if observer is not None:
                observer.steps(which, steps)
    return out


class _Regimes:
    """Classify the square waves' cycles from their interval steps, batch by batch."""

    def __init__(self, points: Points):
        self.points = points
        count = len(points.owner)
        self.result = WaveRegimes(np.full(count, -1, dtype=np.int8), np.zeros(count),
                                  np.zeros(count))
        # (epsilon, width, speed) of each stroke; NaN but square waves
        self.waves = np.array([(s.epsilon, s.width, s.speed) if s.kind == 'square_wave'
                               else (np.nan,) * 3 for s in points.strokes]).reshape(-1, 3)

    def steps(self, which: np.ndarray, steps: np.ndarray) -> None:
        """Classify the square waves among points `which` from their (P, n) interval steps."""
        chosen = self.points.square_wave[which]
        if not chosen.any():
            return
        which, steps = which[chosen], steps[chosen]
        kinds, inverse = np.unique(self.points.owner[which], return_inverse=True)
        stamps = np.stack([self.points.schedules[k].interval_stamps_ns
                           for k in kinds.tolist()])[inverse.ravel()]
        waves = self.waves[self.points.owner[which]]
        found = classify(steps, stamps, waves[:, 0], waves[:, 1], waves[:, 2])
        for target, values in zip(self.result, found):
            target[which] = values


class _Buffers:
    """
    The rows of one batch.step call, in arrays reused from call to call.

    Fresh arrays of megabytes fault their pages in at every call where the allocator
    returns them to the system at once (Dask's workers set MALLOC_TRIM_THRESHOLD_=65536:
    np.repeat of 3 MB took 2.5 ms there, 0.1 ms in a plain process; docs/sweep.md).
    """

    def __init__(self, rows: int, segments: int):
        self.start = np.empty((rows, segments))
        self.end = np.empty((rows, segments))
        self.durations = np.empty(rows)
        self.laws = np.empty((rows, 4))

    def fill(self, parts: Sequence[Intervals], laws: FloatArray,
             n: int) -> Tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Return (start, end, durations, laws) of the points' intervals, each law n times."""
        rows = len(parts) * n
        self.laws[:rows].reshape(len(parts), n, 4)[:] = laws[:, None, :]
        if len(parts) == 1:        # a large body fills a call alone: its arrays as they are
            return parts[0][0], parts[0][1], parts[0][2], self.laws[:rows]
        for j, target in enumerate((self.start, self.end, self.durations)):
            np.concatenate([p[j] for p in parts], out=target[:rows])
        return self.start[:rows], self.end[:rows], self.durations[:rows], self.laws[:rows]


def chunk_points(spec: Spec, index: int) -> Tuple[Points, Tuple[slice, ...]]:
    """Return (Points, region) of chunk `index` of a checked sweep spec."""
    region = grid.slices(spec.shape, block_of(spec), index)
    at = dict(zip(spec.dims, grid.indices(region)))
    count = grid.points_of(region)
    stroke_axes = [a for a in spec.axes if a.name not in FRICTION]
    codes = np.zeros(count, dtype=np.int64)
    for axis in stroke_axes:
        codes = codes * len(axis.values) + at[axis.dim]
    _, first, owner = np.unique(codes, return_index=True, return_inverse=True)
    strokes, rates = [], []
    for where in first.tolist():
        params = dict(schema.DEFAULTS)
        params.update(spec.fixed)
        for axis in stroke_axes:
            value = axis.values[at[axis.dim][where]]
            params[axis.name] = value.item() if isinstance(value, np.generic) else value
        strokes.append(schema.build_stroke(params))
        rates.append(params['gait.rate'])
    laws = np.empty((count, 4))
    by_name = {a.name: a for a in spec.axes}
    for j, name in enumerate(FRICTION):
        axis = by_name.get(name)
        laws[:, j] = spec.fixed[name] if axis is None else axis.values[at[axis.dim]]
    return Points(strokes, owner.ravel(), laws, rates), region


def block_of(spec: Spec) -> Tuple[int, ...]:
    """Return the chunk (block) shape of a spec."""
    return grid.chunk_shape(spec.shape, spec.chunk)


def evaluate_chunk(spec: Spec, index: int) -> dict:
    """
    Evaluate chunk `index` of a checked spec: every stored output over the chunk's block.

    Returns {'index', 'region', 'outputs': {name: array of the block's shape},
    'seconds' (compute time), 'worker' (host:pid that computed it)}.
    """
    start = time.perf_counter()
    points, region = chunk_points(spec, index)
    shape = tuple(s.stop - s.start for s in region)
    values = {name: value.reshape(shape)
              for name, value in compute(points, registry.stored(spec.outputs)).items()}
    return {'index': index, 'region': region, 'outputs': values,
            'seconds': time.perf_counter() - start,
            'worker': f'{socket.gethostname()}:{os.getpid()}'}


def job_outputs(jobs: Sequence[Tuple[Stroke, Friction, float]],
                names: Iterable[str]) -> Dict[str, np.ndarray]:
    """Return {name: (len(jobs),) array} of the named outputs of each (stroke, Friction, rate)."""
    points = Points([j[0] for j in jobs], np.arange(len(jobs)), [j[1].law for j in jobs],
                    [j[2] for j in jobs])
    return compute(points, names)


def compute(points: Points, names: Iterable[str]) -> Dict[str, np.ndarray]:
    """
    Return {name: (P,) array} of the named outputs of the points (registry.OUTPUTS).

    The square waves are classified in the same pass as the displacement if any output
    asks for their regime.
    """
    names = tuple(names)
    points.classify = points.classify or registry.classifies(names)
    return {name: np.asarray(registry.OUTPUTS[name].compute(points),
                             dtype=registry.OUTPUTS[name].dtype) for name in names}
