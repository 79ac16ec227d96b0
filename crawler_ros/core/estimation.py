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
Cycle accounting from measured x1, against the paper (no ROS).

The estimator node and the bag-to-tracker feed (bag/feed.py) share this: odometry samples
(stamp, x1) in, one CycleResult (core.contract) per finished cycle out, compared with the
paper's closed form for the stroke and friction in force, or with the core's exact
simulation where the paper has none (or its formula is not admissible for these
parameters).

Samples may come at any rate and stamps (a real sensor): a cycle closes at its boundary
time, with x there interpolated linearly between the two samples that bracket it (a
sample stamped on the boundary is taken as it is, so the simulator's odometry on the
setpoint grid gives the exact value). Any material point will do: over a whole cycle the
shape returns (2.2), so every point moves by the same displacement as x1.
"""

from collections import deque
from dataclasses import dataclass
import math
from typing import List, Optional, Sequence, Tuple

import numpy as np

from . import params as schema
from .contract import CycleResult, GaitDescription, RunningSummary, SimulatorConfig
from .friction import Friction
from .schedule import cycle_displacements, NS, Schedule
from .theory import predict

BUFFER = 100000  # odometry kept while the gait is not known yet
# A boundary whose bracketing samples are further apart than this fraction of the period
# is not judged: too few samples to say where the body was.
MAX_GAP = 0.25
# Samples (up to and including the closing one) whose scatter about a local quadratic in
# time gives a boundary's noise.
WINDOW = 8
# A sample at most this much [ns] older than the last one was overtaken on its way and
# is dropped; a larger step back is time going back (a restarted source): a resync.
REORDERED = 50_000_000
Z95 = 1.959963984540054  # two-sided 95 % of the normal law


@dataclass(frozen=True)
class Epoch:
    """
    One epoch of the gait as the tracker counts it.

    Attributes:
        description: the gait description of the epoch, as announced.
        params: the default parameters, then the description's: what the prediction takes.
        first_cycle: the cycles before this epoch, numbered on across restarted gait
            generators (the description's own count starts again at each run).
    """

    description: GaitDescription
    params: dict
    first_cycle: int

    @classmethod
    def of(cls, description: GaitDescription, cycles_before_run: int = 0) -> 'Epoch':
        """Return the epoch of a description whose run began after `cycles_before_run`."""
        return cls(description, dict(schema.DEFAULTS, **description.params),
                   description.first_cycle + cycles_before_run)

    @property
    def start_ns(self) -> int:
        """Return the stamp of the epoch's first setpoint [ns]."""
        return self.description.start_ns

    @property
    def begin_ns(self) -> int:
        """Return the stamp of its first setpoint, its transition's if it has one [ns]."""
        return self.description.begin_ns

    @property
    def period_ns(self) -> int:
        """Return the stroke's period [ns]."""
        return self.description.period_ns

    @property
    def epoch(self) -> int:
        """Return the epoch's number within its run."""
        return self.description.epoch


def friction_of(config: SimulatorConfig) -> Friction:
    """
    Return the friction law a simulator config announces.

    Args:
        config: /crawler/config (its friction.* on top of the defaults).

    Returns:
        The law.

    Raises:
        ParamError: the law is not one (a ValueError).
    """
    return schema.build_friction(dict(schema.DEFAULTS, **config.params))


def reference(epoch: Epoch, friction: Friction) -> dict:
    """Predict one cycle: the paper's closed form, else exact simulation."""
    stroke = schema.build_stroke(epoch.params)
    paper = predict(stroke, friction)
    if paper.displacement is not None and paper.admissible:
        return {'predicted': paper.displacement, 'regime': paper.regime,
                'equation': paper.equation}
    schedule = Schedule.of(stroke, epoch.params['gait.rate'])
    simulated = float(cycle_displacements(schedule, friction, 1)[0])
    return {'predicted': simulated, 'regime': paper.regime,
            'equation': f'simulation (paper: {paper.equation})'}


def breather_ratios(params: dict, friction: Friction, measured: float) -> dict:
    """
    Return a breather's friction ratio from one cycle, beside the configured one.

    Args:
        params: the gait's parameters (gait.type, gait.amplitude).
        friction: the law in force.
        measured: the cycle's displacement [m].

    Returns:
        `identified_alpha`, `configured_alpha` for a dry law (3.15), `identified_beta`,
        `configured_beta` for a Newtonian one (3.17), or {} (another stroke or law).
    """
    kind = params['gait.type']
    if kind not in ('breathing', 'constant_length'):
        return {}
    ratio = measured / abs(params['gait.amplitude'])
    if friction.is_dry:
        return {'identified_alpha': 0.5 * (ratio + 1.0), 'configured_alpha': friction.alpha}
    if friction.is_newtonian and ratio < 1.0:
        return {'identified_beta': (1.0 + ratio) / (1.0 - ratio),
                'configured_beta': friction.beta}
    return {}


def errors(measured: float, predicted: float) -> Tuple[float, float]:
    """Return |measured - predicted| [m] and its ratio to |predicted| (inf if that is 0)."""
    absolute = abs(measured - predicted)
    if predicted != 0.0:
        return absolute, absolute / abs(predicted)
    return absolute, (0.0 if absolute == 0.0 else math.inf)


def boundary_value(window: Sequence[Tuple[int, float]],
                   boundary_ns: int) -> Tuple[float, float]:
    """
    Return x [m] at `boundary_ns` and its standard uncertainty [m] from samples `window`.

    `window` is a list of (stamp_ns, x), increasing, whose last two bracket the boundary
    (the last may be on it). x is the linear interpolation between those two (order 1:
    its error is at most h^2 max|x''| / 8 for samples h apart), exact on a sample. The
    uncertainty combines the samples' scatter about a local quadratic in time (residual
    variance s^2, weighted like the interpolation) with the quadratic's estimate of the
    interpolation error |c2| a (h - a) at a distance a from the earlier sample (c2 the
    larger of the quadratic's and the last three samples' second divided difference).
    """
    t1, x1 = window[-1]
    if t1 == boundary_ns or len(window) < 2:
        a, h, x, weights = 0, 1, x1, (0.0, 1.0)
    else:
        t0, x0 = window[-2]
        a, h = boundary_ns - t0, t1 - t0
        w = a / h
        x, weights = x0 + w * (x1 - x0), (1.0 - w, w)
    if len(window) < 4:
        return x, math.nan
    t = (np.array([s for s, _ in window], dtype=float) - boundary_ns) / NS
    y = np.array([v for _, v in window], dtype=float)
    y = y - y[-1]
    scale = max(abs(t[0]), abs(t[-1]), 1e-9)
    coefficients, residuals, *_ = np.polyfit(t / scale, y, 2, full=True)
    dof = len(window) - 3
    variance = float(residuals[0]) / dof if dof > 0 and len(residuals) else 0.0
    # the interpolation's error from the curvature: the fit's, or the last three samples'
    # (a fit over a long window at a low rate averages a boundary's kink away)
    (ta, ya), (tb, yb), (tc, yc) = zip(t[-3:], y[-3:])
    second = ((yc - yb) / (tc - tb) - (yb - ya) / (tb - ta)) / (tc - ta)
    c2 = max(abs(coefficients[0]) / scale ** 2, abs(second))
    bias = c2 * (a / NS) * ((h - a) / NS)
    noise = variance * (weights[0] ** 2 + weights[1] ** 2)
    return x, math.sqrt(noise + bias * bias)


class CycleTracker:
    """
    Finds cycle boundaries in odometry and yields one result per finished cycle.

    The gait comes in epochs: a change takes effect at a cycle boundary, which closes
    the last cycle of the old epoch and opens the first of the new one. Each epoch
    owns the boundaries from its start to the next epoch's start; every global cycle is
    reported once. A restarted gait generator is a new `run` (its epochs and cycles
    count from 0 again): its cycles are numbered on from the last one reported.

    `obstacle` says why the last sample closed nothing when it could not (no gait known,
    stamps outside the schedule, time going back, too few samples), '' otherwise.
    """

    def __init__(self):
        self.epochs = {}
        self.boundaries = {}
        self.buffer = deque(maxlen=BUFFER)
        self.references = {}
        self.reported = set()
        self.missed_cycles = set()
        self.resyncs = 0
        self.runs = {}
        self.obstacle = ''
        self.closed = []  # (predicted, measured, uncertainty) of the cycles reported
        self._open_samples = {}
        self.reordered = 0
        self.last_cycle = {}
        self.spans = []

    @property
    def missed(self) -> int:
        """Return how many cycles were missed: no boundary opened them."""
        return len(self.missed_cycles)

    @property
    def gait(self) -> Optional[Epoch]:
        """Return the latest epoch, None before any gait."""
        return self.epochs[max(self.epochs)] if self.epochs else None

    def epoch_of(self, stamp_ns: int) -> Optional[Epoch]:
        """
        Return the epoch a cycle closing at `stamp_ns` belongs to.

        Args:
            stamp_ns: the cycle's closing boundary [ns] (CycleResult.stamp_ns).

        Returns:
            The latest epoch begun before it (a new epoch begins at the boundary that
            closes the old one's last cycle), None if there is none.
        """
        begun = [start for start in self.epochs if start < stamp_ns]
        return self.epochs[max(begun)] if begun else None

    def set_gait(self, description: GaitDescription, friction: Friction) -> list:
        """Add an epoch (or replace one with the same start); rescan odometry after it."""
        run = description.run
        if run not in self.runs:
            self.runs[run] = max(self.reported, default=0)
        gait = Epoch.of(description, self.runs[run])
        known = self.epochs.get(gait.start_ns)
        if known is not None and known.epoch >= gait.epoch:
            return []
        # what the run announced before from this epoch's first setpoint on is replaced (a
        # change announced again for the same boundary: its transition, its start may differ)
        for start, other in list(self.epochs.items()):
            if (other.description.run == run and start >= gait.begin_ns
                    and other.epoch < gait.epoch):
                del self.epochs[start]
                self.last_cycle.pop(start, None)
        self.epochs[gait.start_ns] = gait
        self.last_cycle[gait.start_ns] = self._last_cycle(gait)
        self.spans = self._epoch_spans()
        samples = list(self.buffer)
        results = []
        for k in range(len(samples)):
            if samples[k][0] >= gait.start_ns:
                window = samples[max(0, k - WINDOW + 1):k + 1]
                previous = window[-2][0] if k else None
                results += self._scan(window[-1][0], previous, lambda w=window: w, friction)
        return results

    def _last_cycle(self, gait: Epoch) -> Optional[int]:
        """Return the number of the epoch's last cycle (held, or finite), None if it runs on."""
        description = gait.description
        if description.held_ns is not None:
            return gait.first_cycle + (description.held_ns - gait.start_ns) // gait.period_ns
        cycles = description.cycles
        return cycles + self.runs[description.run] if cycles else None

    def _epoch_spans(self):
        """
        (epoch, its start, where the next begins or None) in time order.

        An epoch's boundaries run up to the first setpoint of the next: its transition's,
        if it has one. The transition itself is no cycle (its shape does not return): no
        boundary falls in it, and the next epoch's first cycle opens at its end.
        """
        starts = sorted(self.epochs)
        return [(self.epochs[s], s,
                 self.epochs[starts[i + 1]].begin_ns if i + 1 < len(starts) else None)
                for i, s in enumerate(starts)]

    def add(self, stamp_ns: int, x1: float, friction: Friction) -> list:
        """
        Feed one odometry sample.

        Args:
            stamp_ns: the sample's time [ns].
            x1: x of a material point [m].
            friction: the law in force (the prediction's).

        Returns:
            The CycleResults of the cycles it closes (each with `stamp_ns`, the exact stamp
            of its closing boundary).
        """
        buffer = self.buffer
        if buffer and stamp_ns <= buffer[-1][0]:
            if stamp_ns == buffer[-1][0]:
                return []  # the same sample again (two readers)
            if buffer[-1][0] - stamp_ns < REORDERED:
                self.reordered += 1  # overtaken on the way (best effort): dropped
                return []
            # time went back: a restarted source replaying the history, or a clock jump;
            # its x1 may have a new origin, so no open cycle may be closed across it
            self.boundaries.clear()
            self._open_samples.clear()
            buffer.clear()
            self.resyncs += 1
            went_back = True
        else:
            went_back = False
        previous = buffer[-1][0] if buffer else None
        buffer.append((stamp_ns, x1))

        def window() -> List[Tuple[int, float]]:
            """Return the last WINDOW samples (stamp_ns, x1 [m]), oldest first."""
            count = min(WINDOW, len(buffer))
            return [buffer[-k] for k in range(count, 0, -1)]
        results = self._scan(stamp_ns, previous, window, friction)
        if went_back and not results:
            self.obstacle = 'time going back'
        return results

    def _scan(self, stamp_ns: int, previous, window, friction: Friction):
        """Close every boundary in (previous sample, this sample] of every epoch."""
        for key in self._open_samples:
            self._open_samples[key] += 1
        if not self.epochs:
            self.obstacle = 'no gait known'
            return []
        low = stamp_ns - 1 if previous is None else previous
        results = []
        spans = self.spans
        if stamp_ns < spans[0][1]:
            self.obstacle = 'stamps outside the schedule (before the gait starts)'
        for gait, start, stop in spans:
            if stamp_ns < start or (stop is not None and low >= stop):
                continue
            period = gait.period_ns
            first = max(0, -(-(low + 1 - start) // period))
            last = (min(stamp_ns, stop) if stop is not None else stamp_ns) - start
            for cycle in range(first, last // period + 1):
                results += self._boundary(gait, cycle, start + cycle * period, window(),
                                          friction)
        return results

    def _boundary(self, gait: Epoch, cycle: int, boundary: int, window, friction):
        number = gait.first_cycle + cycle
        end = self.last_cycle.get(gait.start_ns)
        if end is not None and number > end:
            self.obstacle = 'stamps outside the schedule (after the last cycle)'
            return []
        gap = window[-1][0] - window[-2][0] if len(window) > 1 else 0
        if window[-1][0] != boundary and (len(window) < 2 or gap > MAX_GAP * gait.period_ns):
            self.obstacle = (f'too few samples (a gap of {gap / NS:.3g} s at a boundary, '
                             f'period {gait.period_ns / NS:.3g} s)')
            self.boundaries.pop((gait.start_ns, cycle - 1), None)
            return []
        x, uncertainty = boundary_value(window, boundary)
        self.boundaries[(gait.start_ns, cycle)] = (boundary, x, uncertainty)
        self._open_samples[(gait.start_ns, cycle)] = 0
        # only the previous boundary opens a cycle: older ones would pile up for ever
        opening = self.boundaries.pop((gait.start_ns, cycle - 1), None)
        samples = self._open_samples.pop((gait.start_ns, cycle - 1), 0)
        if cycle == 0 or number in self.reported:
            return []
        if opening is None:
            self.missed_cycles.add(number)
            return []
        self.reported.add(number)
        self.missed_cycles.discard(number)
        self.obstacle = ''
        return [self._result(gait, number, opening, (boundary, x, uncertainty), samples,
                             friction)]

    def _result(self, gait: Epoch, number: int, opening, closing, samples: int,
                friction: Friction) -> CycleResult:
        key = (gait.epoch, gait.start_ns, friction)
        if key not in self.references:
            self.references[key] = reference(gait, friction)
        ref = self.references[key]
        (t0, x0, u0), (t1, x1, u1) = opening, closing
        measured = x1 - x0
        uncertainty = math.hypot(u0, u1)
        absolute, relative = errors(measured, ref['predicted'])
        result = CycleResult(
            number, t0 / NS, t1 / NS, measured, ref['predicted'], absolute, relative,
            ref['regime'], ref['equation'],
            uncertainty if math.isfinite(uncertainty) else None, samples,
            **breather_ratios(gait.params, friction, measured), stamp_ns=t1)
        self.closed.append((ref['predicted'], measured, result.uncertainty))
        return result

    def summary(self, tolerance: float, upto: Optional[int] = None) -> Optional[RunningSummary]:
        """
        Return the running summary of the cycles with the latest prediction.

        n, mean, std (sample standard deviation), standard_error: the larger of std/sqrt(n)
        and the propagated per-cycle uncertainty sqrt(sum u^2)/n; `agrees`: |mean -
        predicted| <= tolerance |predicted| + 1.96 standard_error.

        Args:
            tolerance: estimator.tolerance, relative.
            upto: over the first `upto` cycles reported only (default all).

        Returns:
            The summary (its cycle_reported unset), None before the first cycle.
        """
        closed = self.closed[:upto]
        if not closed:
            return None
        predicted = closed[-1][0]
        same = [(m, u) for p, m, u in closed if p == predicted]
        values = np.array([m for m, _ in same])
        n = len(values)
        mean = float(values.mean())
        std = float(values.std(ddof=1)) if n > 1 else 0.0
        known = [u for _, u in same if u is not None]
        propagated = math.sqrt(sum(u * u for u in known)) / len(known) if known else 0.0
        standard_error = max(std / math.sqrt(n), propagated)
        margin = tolerance * abs(predicted) + Z95 * standard_error
        return RunningSummary(n, mean, std, standard_error, predicted, mean - predicted,
                              bool(abs(mean - predicted) <= margin))


def within(result: CycleResult, tolerance: float) -> bool:
    """Tell whether a cycle agrees: |error| <= tolerance |predicted| + 1.96 u (u unknown: 0)."""
    u = result.uncertainty or 0.0
    return result.abs_error <= tolerance * abs(result.predicted) + Z95 * u
