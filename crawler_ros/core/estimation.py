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
Cycle accounting and substrate identification from measured x1 (no ROS).

The estimator node and `crawler bag replay` share this: odometry samples (stamp, x1)
in, one result per finished cycle out, compared with the paper's closed form for the
stroke and friction in force, or with the core's exact simulation where the paper has
none (or its formula is not admissible for these parameters).
"""

from collections import deque
import dataclasses
from dataclasses import dataclass
import math

from . import params as schema
from .friction import Friction
from .schedule import cycle_displacements, NS, Schedule
from .theory import predict

BUFFER = 100000  # odometry kept while the gait is not known yet


@dataclass(frozen=True)
class Gait:
    """One epoch of the gait as published on /crawler/gait."""

    params: dict
    start_ns: int
    period_ns: int
    first_cycle: int
    epoch: int

    @classmethod
    def from_description(cls, description: dict) -> 'Gait':
        params = dict(schema.DEFAULTS, **description['params'])
        return cls(params, int(description['start_ns']),
                   int(description['schedule']['period_ns']),
                   int(description['first_cycle']), int(description['epoch']))


def reference(gait: Gait, friction: Friction) -> dict:
    """Predict one cycle: the paper's closed form, else exact simulation."""
    stroke = schema.build_stroke(gait.params)
    paper = predict(stroke, friction)
    if paper.displacement is not None and paper.admissible:
        return {'predicted': paper.displacement, 'regime': paper.regime,
                'equation': paper.equation}
    schedule = Schedule.of(stroke, gait.params['gait.rate'])
    simulated = float(cycle_displacements(schedule, friction, 1)[0])
    return {'predicted': simulated, 'regime': paper.regime,
            'equation': f'simulation (paper: {paper.equation})'}


def identify(gait: Gait, friction: Friction, measured: float) -> dict:
    """Identify alpha from a dry breather (3.15), beta from a Newtonian one (3.17)."""
    kind = gait.params['gait.type']
    if kind not in ('breathing', 'constant_length'):
        return {}
    ratio = measured / abs(gait.params['gait.amplitude'])
    if friction.is_dry:
        return {'identified_alpha': 0.5 * (ratio + 1.0), 'configured_alpha': friction.alpha}
    if friction.is_newtonian and ratio < 1.0:
        return {'identified_beta': (1.0 + ratio) / (1.0 - ratio),
                'configured_beta': friction.beta}
    return {}


def errors(measured: float, predicted: float):
    absolute = abs(measured - predicted)
    if predicted != 0.0:
        return absolute, absolute / abs(predicted)
    return absolute, (0.0 if absolute == 0.0 else math.inf)


class CycleTracker:
    """
    Finds cycle boundaries in odometry and yields one result per finished cycle.

    The gait comes in epochs: a change takes effect at a cycle boundary, which closes
    the last cycle of the old epoch and opens the first of the new one. Each epoch
    owns the stamps from its start to the next epoch's start; every global cycle is
    reported once. A restarted gait generator is a new `run` (its epochs and cycles
    count from 0 again): its cycles are numbered on from the last one reported.
    """

    def __init__(self):
        self.epochs = {}
        self.boundaries = {}
        self.buffer = deque(maxlen=BUFFER)
        self.references = {}
        self.reported = set()
        self.missed = 0
        self.resyncs = 0
        self.runs = {}

    @property
    def gait(self):
        return self.epochs[max(self.epochs)] if self.epochs else None

    def set_gait(self, description: dict, friction: Friction):
        """Add an epoch (or replace one with the same start); rescan odometry after it."""
        gait = Gait.from_description(description)
        run = description.get('run')
        if run not in self.runs:
            self.runs[run] = max(self.reported, default=0)
        gait = dataclasses.replace(gait, first_cycle=gait.first_cycle + self.runs[run])
        known = self.epochs.get(gait.start_ns)
        if known is not None and known.epoch >= gait.epoch:
            return []
        self.epochs[gait.start_ns] = gait
        results = []
        for stamp, x1 in list(self.buffer):
            if stamp >= gait.start_ns:
                results += self.add(stamp, x1, friction, buffer=False)
        return results

    def _owners(self, stamp_ns: int):
        """Return the epoch a stamp belongs to, and the previous one if the stamp ends it."""
        starts = sorted(s for s in self.epochs if s <= stamp_ns)
        if not starts:
            return []
        owners = [self.epochs[starts[-1]]]
        if stamp_ns == starts[-1] and len(starts) > 1:
            owners.insert(0, self.epochs[starts[-2]])
        return owners

    def add(self, stamp_ns: int, x1: float, friction: Friction, buffer: bool = True):
        """
        Feed one odometry sample; returns the results of cycles it finishes.

        A result holds the keys of /crawler/progress plus `stamp_ns`, the exact stamp
        of the closing sample.
        """
        if buffer:
            if self.buffer and stamp_ns < self.buffer[-1][0]:
                # time went back: a restarted simulator replaying the setpoints' history;
                # its x1 has a new origin, so no open cycle may be closed across it
                self.boundaries.clear()
                self.resyncs += 1
            self.buffer.append((stamp_ns, x1))
        results = []
        for gait in self._owners(stamp_ns):
            cycle, rest = divmod(stamp_ns - gait.start_ns, gait.period_ns)
            if rest:
                continue
            self.boundaries[(gait.start_ns, cycle)] = (stamp_ns, x1)
            # only the previous boundary opens a cycle: older ones would pile up for ever
            opening = self.boundaries.pop((gait.start_ns, cycle - 1), None)
            number = gait.first_cycle + cycle
            if cycle == 0 or number in self.reported:
                continue
            if opening is None:
                self.missed += 1
                continue
            self.reported.add(number)
            results.append(self._result(gait, number, opening, (stamp_ns, x1), friction))
        return results

    def _result(self, gait: Gait, number: int, opening, closing, friction: Friction) -> dict:
        key = (gait.epoch, gait.start_ns, friction)
        if key not in self.references:
            self.references[key] = reference(gait, friction)
        ref = self.references[key]
        (t0, x0), (t1, x1) = opening, closing
        measured = x1 - x0
        absolute, relative = errors(measured, ref['predicted'])
        result = {'cycle': number, 't_start': t0 / NS, 't_end': t1 / NS,
                  'measured': measured, 'predicted': ref['predicted'],
                  'abs_error': absolute, 'rel_error': relative, 'regime': ref['regime'],
                  'equation': ref['equation'], 'stamp_ns': t1}
        result.update(identify(gait, friction, measured))
        return result
