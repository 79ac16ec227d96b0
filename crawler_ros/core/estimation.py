"""Cycle accounting and substrate identification from measured x1 (no ROS).

The estimator node and `crawler bag replay` share this: odometry samples (stamp, x1)
in, one result per finished cycle out, compared with the paper's closed form for the
stroke and friction in force, or with the core's exact simulation where the paper has
none (or its formula is not admissible for these parameters).
"""

from collections import deque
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
    """The prediction for one cycle: the paper's closed form, else exact simulation."""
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
    """alpha from a dry breather (3.15), beta from a Newtonian one (3.17)."""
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
    """Finds cycle boundaries in odometry and yields one result per finished cycle."""

    def __init__(self):
        self.gait = None
        self.boundaries = {}
        self.buffer = deque(maxlen=BUFFER)
        self.references = {}
        self.missed = 0

    def set_gait(self, description: dict, friction: Friction):
        """A new epoch; odometry seen before it is scanned again for its boundaries."""
        gait = Gait.from_description(description)
        if self.gait is not None and (gait.epoch, gait.start_ns) == (self.gait.epoch,
                                                                     self.gait.start_ns):
            return []
        self.gait = gait
        self.boundaries = {}
        results = []
        for stamp, x1 in list(self.buffer):
            results += self.add(stamp, x1, friction, buffer=False)
        return results

    def add(self, stamp_ns: int, x1: float, friction: Friction, buffer: bool = True):
        """Feed one odometry sample; returns the results of cycles it finishes.

        A result holds the keys of /crawler/progress plus `stamp_ns`, the exact stamp
        of the closing sample.
        """
        if buffer:
            self.buffer.append((stamp_ns, x1))
        gait = self.gait
        if gait is None:
            return []
        cycle, rest = divmod(stamp_ns - gait.start_ns, gait.period_ns)
        if rest or cycle < 0 or cycle in self.boundaries:
            return []
        self.boundaries[cycle] = (stamp_ns, x1)
        if cycle == 0:
            return []
        if cycle - 1 not in self.boundaries:
            self.missed += 1
            return []
        (t0, x0), (t1, _) = self.boundaries.pop(cycle - 1), (stamp_ns, x1)
        key = (gait.epoch, gait.start_ns, friction)
        if key not in self.references:
            self.references[key] = reference(gait, friction)
        ref = self.references[key]
        measured = x1 - x0
        absolute, relative = errors(measured, ref['predicted'])
        result = {'cycle': gait.first_cycle + cycle, 't_start': t0 / NS, 't_end': t1 / NS,
                  'measured': measured, 'predicted': ref['predicted'],
                  'abs_error': absolute, 'rel_error': relative, 'regime': ref['regime'],
                  'equation': ref['equation'], 'stamp_ns': t1}
        result.update(identify(gait, friction, measured))
        return [result]
