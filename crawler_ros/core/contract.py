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
The records that travel between the parts: one type each, one parser each (no ROS).

What the nodes publish, the bags hold and the tools print, as frozen dataclasses:

- `GaitDescription`: the JSON document on /crawler/gait (its `GaitSchedule`, and the
  `GaitTransition` that leads to it);
- `SimulatorConfig`: the JSON document on /crawler/config;
- `CycleResult`: one /crawler/progress status, a closed cycle against the paper;
- `RunningSummary`: one /crawler/summary status;
- `TwinCycle`: one /crawler/twin/progress status, a cycle's deviation from the twin;
- `IdentifiedLaw` (with `Coefficient`, `NextExperiment`, `Comparison` and its
  `ModelScore`, `ModelTest`, `Separation`): one /crawler/identified status, and the
  document of `crawler identify --json`.

Each has `to_json`/`from_json` (the JSON text; `to_dict`/`from_dict` the same document as a
dict), and the status records `to_pairs`/`from_pairs`: DiagnosticStatus values as plain
(key, value) string pairs, numbers in `repr` precision (the node side wraps them in
KeyValue). "Unknown" is None in a record; on the wire it stays as docs/interfaces.md says
(`uncertainty` -1). Keys a record does not know are ignored, so a newer writer's extra key
does not break an older reader. A malformed document raises `ContractError` naming the
record and the field. Only the standard library is imported: every part may use this.
"""

from dataclasses import dataclass, field
import json
import math
from typing import Any, Callable, ClassVar, Iterable, Mapping, Optional, Self, Union

NS = 1_000_000_000
# The wire's value of an unknown uncertainty (docs/interfaces.md, /crawler/progress).
UNKNOWN_UNCERTAINTY = -1.0

Pairs = Union[Mapping[str, str], Iterable[tuple]]


class ContractError(ValueError):
    """A malformed document or status: the message names the record and the field."""


# -- checking values ------------------------------------------------------------------------

_MISSING = object()


def _shown(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + '...'


def _get(document: Mapping, key: str, record: str, default: Any = _MISSING) -> Any:
    if key in document:
        return document[key]
    if default is _MISSING:
        raise ContractError(f'{record}: no {key}')
    return default


def _integer(value: Any, key: str, record: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ContractError(f'{record}: {key} must be an integer, got {_shown(value)}')
    return int(value)


def _number(value: Any, key: str, record: str, infinite: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ContractError(f'{record}: {key} must be a number, got {_shown(value)}')
    value = float(value)
    if math.isnan(value) or (math.isinf(value) and not infinite):
        raise ContractError(f'{record}: {key} must be finite, got {value!r}')
    return value


def _optional_number(value: Any, key: str, record: str) -> Optional[float]:
    return None if value is None else _number(value, key, record)


def _text(value: Any, key: str, record: str) -> str:
    if not isinstance(value, str):
        raise ContractError(f'{record}: {key} must be a string, got {_shown(value)}')
    return value


def _flag(value: Any, key: str, record: str) -> bool:
    if not isinstance(value, bool):
        raise ContractError(f'{record}: {key} must be true or false, got {_shown(value)}')
    return value


def _mapping(value: Any, key: str, record: str) -> dict:
    if not isinstance(value, Mapping):
        raise ContractError(f'{record}: {key} must be an object, got {_shown(value)}')
    return dict(value)


def _list(value: Any, key: str, record: str) -> list:
    if not isinstance(value, (list, tuple)):
        raise ContractError(f'{record}: {key} must be a list, got {_shown(value)}')
    return list(value)


class _Fields:
    """The fields of one JSON object of a record, each read and checked by its type."""

    def __init__(self, document: Mapping, record: str, prefix: str = '') -> None:
        self._document, self._record, self._prefix = document, record, prefix

    def __call__(self, check: Callable[..., Any], key: str, default: Any = _MISSING,
                 **options: Any) -> Any:
        # `check(value, name, record)` raises ContractError naming prefix + key; a missing
        # key without a default is an error naming the key
        return check(_get(self._document, key, self._record, default), self._prefix + key,
                     self._record, **options)


def raw_json(text: Union[str, bytes], record: str) -> Any:
    """
    Parse the JSON text of a document and check nothing else.

    For tools that show what was recorded as it is (`crawler bag info`); every other reader
    takes a record's `from_json`.

    Args:
        text: the JSON text.
        record: what it should be, for the error ('gait description').

    Returns:
        The JSON value.

    Raises:
        ContractError: not JSON.
    """
    try:
        return json.loads(text)
    except (TypeError, ValueError) as error:
        raise ContractError(f'{record}: not JSON ({error}): {_shown(text)}') from None


def _document(text: Union[str, bytes], record: str) -> dict:
    """Parse JSON text that must hold an object."""
    return _mapping(raw_json(text, record), 'the document', record)


class _Record:
    """What every record shares: its JSON text is the JSON of its `to_dict`."""

    RECORD: ClassVar[str] = 'record'  # its name in errors (a status record's: the status's)
    SORTED: ClassVar[bool] = True     # the wire's documents have their keys sorted

    def to_dict(self) -> dict:
        """Return the JSON-able dict (every record has its own)."""
        raise NotImplementedError

    @classmethod
    def from_dict(cls, document: Any) -> Self:
        """Read the dict of `to_dict` (every record has its own)."""
        raise NotImplementedError

    def to_json(self, indent: Optional[int] = None) -> str:
        """Return the JSON text of `to_dict`."""
        return json.dumps(self.to_dict(), sort_keys=self.SORTED, indent=indent,
                          allow_nan=False)

    @classmethod
    def from_json(cls, text: Union[str, bytes]) -> Self:
        """Read the JSON text of `to_json` (ContractError if malformed)."""
        return cls.from_dict(_document(text, cls.RECORD))


# -- key/value pairs ----------------------------------------------------------------------

def pairs_dict(pairs: Pairs, record: str) -> dict:
    """
    Return a status's values as {key: value}, both strings.

    Args:
        pairs: (key, value) pairs, or a mapping of them.
        record: the status's name, for the error.

    Returns:
        The values by key, in order.

    Raises:
        ContractError: a key appears twice, or a key or value is not a string.
    """
    items = pairs.items() if isinstance(pairs, Mapping) else pairs
    values = {}
    for item in items:
        try:
            key, value = item
        except (TypeError, ValueError):
            raise ContractError(f'{record}: not a (key, value) pair: {_shown(item)}') from None
        if not isinstance(key, str) or not isinstance(value, str):
            raise ContractError(f'{record}: key and value must be strings, got '
                                f'{_shown(key)}: {_shown(value)}')
        if key in values:
            raise ContractError(f'{record}: key {key} appears twice')
        values[key] = value
    return values


def status_pairs(status: Any) -> list:
    """
    Return the (key, value) pairs of a DiagnosticStatus (rclpy's or a bag reader's).

    Args:
        status: any object with `values`, each with `key` and `value` (the message type is
            not imported here).

    Returns:
        The pairs, in order.
    """
    return [(kv.key, kv.value) for kv in status.values]


def stamp_ns(stamp: Any) -> int:
    """
    Return a builtin_interfaces/Time (or any `sec`, `nanosec` pair) in nanoseconds.

    Args:
        stamp: a message stamp, rclpy's or a bag reader's.

    Returns:
        sec * 1e9 + nanosec, an integer.
    """
    return int(stamp.sec) * NS + int(stamp.nanosec)


def _wire(value: Any, kind: type = float) -> str:
    """Return a value as the nodes write it: strings as they are, numbers in repr precision."""
    if kind is str:
        return value
    return repr(kind(value))  # numpy's scalars too: repr(float), not 'np.float64(...)'


def _parse_int(values: dict, key: str, record: str) -> int:
    text = _get(values, key, record)
    try:
        return int(text)
    except ValueError:
        raise ContractError(f'{record}: {key} must be an integer, got {_shown(text)}') from None


def _parse_float(values: dict, key: str, record: str, infinite: bool = False) -> float:
    text = _get(values, key, record)
    try:
        value = float(text)
    except ValueError:
        raise ContractError(f'{record}: {key} must be a number, got {_shown(text)}') from None
    return _number(value, key, record, infinite)


def _parse_optional_float(values: dict, key: str, record: str) -> Optional[float]:
    return _parse_float(values, key, record) if key in values else None


def _parse_bool(values: dict, key: str, record: str) -> bool:
    text = _get(values, key, record)
    if text not in ('True', 'False'):
        raise ContractError(f'{record}: {key} must be True or False, got {_shown(text)}')
    return text == 'True'


# -- /crawler/gait --------------------------------------------------------------------------

@dataclass(frozen=True)
class GaitSchedule:
    """
    When the setpoints of a gait are stamped: `schedule` of /crawler/gait.

    Setpoint k is stamped start_ns + (k // n) period_ns + offsets_ns[k % n], n the number
    of offsets (core.schedule.Schedule holds the same, with the lengths).
    """

    period_ns: int
    offsets_ns: tuple

    def __post_init__(self) -> None:
        """Check the period and the offsets (ContractError if malformed)."""
        record = GaitDescription.RECORD
        if _integer(self.period_ns, 'schedule.period_ns', record) <= 0:
            raise ContractError(f'{record}: schedule.period_ns must be > 0, got '
                                f'{self.period_ns}')
        offsets = tuple(_integer(v, 'schedule.offsets_ns', record) for v in self.offsets_ns)
        if not offsets:
            raise ContractError(f'{record}: schedule.offsets_ns must not be empty')
        if any(not 0 <= v < self.period_ns for v in offsets) or list(offsets) != sorted(
                set(offsets)):
            raise ContractError(f'{record}: schedule.offsets_ns must increase within '
                                f'[0, period_ns), got {_shown(list(offsets))}')
        object.__setattr__(self, 'offsets_ns', offsets)

    def to_dict(self) -> dict:
        """Return the JSON-able dict: `period_ns`, `offsets_ns` (a list)."""
        return {'period_ns': self.period_ns, 'offsets_ns': list(self.offsets_ns)}

    @classmethod
    def from_dict(cls, document: Any) -> 'GaitSchedule':
        """Read `schedule` of a gait description (ContractError if malformed)."""
        record = GaitDescription.RECORD
        document = _mapping(document, 'schedule', record)
        offsets = _get(document, 'offsets_ns', record)
        if not isinstance(offsets, (list, tuple)):
            raise ContractError(f'{record}: schedule.offsets_ns must be a list, got '
                                f'{_shown(offsets)}')
        return cls(_get(document, 'period_ns', record), tuple(offsets))


@dataclass(frozen=True)
class GaitTransition:
    """
    The straight path from one stroke's last shape to the next one's first: `transition`.

    A gait epoch of its own, announced with the epoch it leads to and run just before it:
    setpoint k is stamped start_ns + offsets_ns[k] and carries the lengths
    start + (offsets_ns[k] / period_ns) (end - start); the next epoch's first setpoint (its
    `start_ns`, start_ns + period_ns) is `end`. It is not a cycle (the shape does not
    return): the estimator does not judge it.

    Attributes:
        epoch: its epoch number (the epoch it leads to is the next).
        start_ns: the stamp of its first setpoint, the shape `start` [ns].
        schedule: its stamps: period_ns is its duration.
        start: the shape it leaves, one length per segment [m] (`from` on the wire).
        end: the shape it reaches [m] (`to`).
    """

    epoch: int
    start_ns: int
    schedule: GaitSchedule
    start: tuple
    end: tuple

    def __post_init__(self) -> None:
        """Check the shapes: as many finite, positive lengths each (ContractError if not)."""
        record = GaitDescription.RECORD
        shapes = []
        for key, shape in (('from', self.start), ('to', self.end)):
            values = tuple(_number(v, f'transition.{key}', record)
                           for v in _list(shape, f'transition.{key}', record))
            if not values or min(values) <= 0.0:
                raise ContractError(f'{record}: transition.{key} must hold lengths > 0, got '
                                    f'{_shown(list(values))}')
            shapes.append(values)
        if len(shapes[0]) != len(shapes[1]):
            raise ContractError(f'{record}: transition.from and transition.to must hold as '
                                'many lengths')
        object.__setattr__(self, 'start', shapes[0])
        object.__setattr__(self, 'end', shapes[1])

    @property
    def end_ns(self) -> int:
        """Return the stamp at which the transition reaches `end`: the next epoch's start."""
        return self.start_ns + self.schedule.period_ns

    def to_dict(self) -> dict:
        """Return the JSON-able dict: `epoch`, `start_ns`, `schedule`, `from`, `to`."""
        return {'epoch': self.epoch, 'start_ns': self.start_ns,
                'schedule': self.schedule.to_dict(), 'from': list(self.start),
                'to': list(self.end)}

    @classmethod
    def from_dict(cls, document: Any) -> 'GaitTransition':
        """Read `transition` of a gait description (ContractError if malformed)."""
        record = GaitDescription.RECORD
        document = _mapping(document, 'transition', record)
        read = _Fields(document, record, 'transition.')
        return cls(read(_integer, 'epoch'), read(_integer, 'start_ns'),
                   GaitSchedule.from_dict(_get(document, 'schedule', record)),
                   _get(document, 'from', record), _get(document, 'to', record))


@dataclass(frozen=True)
class GaitDescription(_Record):
    """
    The gait in force, as the gait generator announces it on /crawler/gait.

    One epoch of a run: it holds from `start_ns` until the next epoch's start. The
    dicts (`stroke`, `params`) are the document's and are not to be changed.

    Attributes:
        kind: the stroke's kind, `type` on the wire (`gait.type`; a composite stride is a
            `polygon`).
        stroke: the stroke's own description (core.strokes: type, period, kinks, ...).
        params: every body.* and gait.* parameter in force.
        rate: gait.rate [setpoints/s].
        fast: sim.fast.
        cycles: gait.cycles (0: forever).
        epoch: 0, then +1 at each accepted change.
        start_ns: the stamp of the epoch's first setpoint [ns].
        first_cycle: cycles completed before this epoch.
        run: `<wall time ns>-<pid>` of the gait generator (a restart is a new run).
        schedule: when the setpoints are stamped.
        transition: the path run before `start_ns` from the previous epoch's last shape
            to this one's first (an epoch of its own), None if the shapes are one.
        held_ns: the stamp of the epoch's last setpoint when the gait generator held the
            shape there (paused at a cycle boundary, deactivated), None if it did not.
    """

    kind: str
    stroke: dict
    params: dict
    rate: float
    fast: bool
    cycles: int
    epoch: int
    start_ns: int
    first_cycle: int
    run: str
    schedule: GaitSchedule
    transition: Optional[GaitTransition] = None
    held_ns: Optional[int] = None

    RECORD: ClassVar[str] = 'gait description'

    def __post_init__(self) -> None:
        """Check that the transition leads to the start and the hold is after it."""
        record = self.RECORD
        if self.transition is not None and self.transition.end_ns != self.start_ns:
            raise ContractError(f'{record}: transition.start_ns + its period_ns must be '
                                f'start_ns, got {self.transition.end_ns} and {self.start_ns}')
        if self.held_ns is not None and self.held_ns < self.start_ns:
            raise ContractError(f'{record}: held_ns must be >= start_ns, got {self.held_ns}')

    @property
    def period_ns(self) -> int:
        """Return the period of the stroke [ns]."""
        return self.schedule.period_ns

    @property
    def begin_ns(self) -> int:
        """Return the stamp of the epoch's first setpoint, its transition's if it has one."""
        return self.transition.start_ns if self.transition is not None else self.start_ns

    def end_ns(self) -> Optional[int]:
        """
        Return the stamp of the epoch's last setpoint, if it has one [ns].

        Returns:
            held_ns if the shape was held there; else, for a finite gait, start_ns +
            (cycles - first_cycle) period_ns; None if the gait runs on.
        """
        if self.held_ns is not None:
            return self.held_ns
        if not self.cycles:
            return None
        return self.start_ns + (self.cycles - self.first_cycle) * self.schedule.period_ns

    def to_dict(self) -> dict:
        """Return the JSON-able dict of /crawler/gait (`transition`, `held_ns` if there)."""
        document = {'type': self.kind, 'stroke': dict(self.stroke),
                    'params': dict(self.params), 'rate': self.rate, 'fast': self.fast,
                    'epoch': self.epoch, 'start_ns': self.start_ns,
                    'first_cycle': self.first_cycle, 'cycles': self.cycles, 'run': self.run,
                    'schedule': self.schedule.to_dict()}
        if self.transition is not None:
            document['transition'] = self.transition.to_dict()
        if self.held_ns is not None:
            document['held_ns'] = self.held_ns
        return document

    @classmethod
    def from_dict(cls, document: Any) -> 'GaitDescription':
        """
        Read a gait description.

        `start_ns` and `schedule` are required; the other keys, which every gait generator
        writes, default to what a reader assumes without them: no type or stroke, the
        default parameters, the rate and the cycles from the parameters (else 0: forever),
        real time, epoch 0, no cycle before, run ''.

        Args:
            document: the JSON document, as a dict.

        Returns:
            The record.

        Raises:
            ContractError: a key is missing or of the wrong type.
        """
        record = cls.RECORD
        document = _mapping(document, 'the document', record)
        read = _Fields(document, record)
        params = read(_mapping, 'params', {})
        stroke = read(_mapping, 'stroke', {})
        kind = _get(document, 'type', record, stroke.get('type', params.get('gait.type', '')))
        rate = _get(document, 'rate', record, params.get('gait.rate', 0.0))
        first_cycle = read(_integer, 'first_cycle', 0)
        cycles = read(_integer, 'cycles', params.get('gait.cycles', 0))
        if first_cycle < 0 or cycles < 0:
            raise ContractError(f'{record}: cycles and first_cycle must be >= 0, got '
                                f'{cycles} and {first_cycle}')
        return cls(kind=_text(kind, 'type', record), stroke=stroke, params=params,
                   rate=_number(rate, 'rate', record),
                   fast=read(_flag, 'fast', False), cycles=cycles,
                   epoch=read(_integer, 'epoch', 0), start_ns=read(_integer, 'start_ns'),
                   first_cycle=first_cycle, run=read(_text, 'run', ''),
                   schedule=GaitSchedule.from_dict(_get(document, 'schedule', record)),
                   transition=(GaitTransition.from_dict(document['transition'])
                               if document.get('transition') is not None else None),
                   held_ns=(_integer(document['held_ns'], 'held_ns', record)
                            if document.get('held_ns') is not None else None))


# -- /crawler/config ------------------------------------------------------------------------

@dataclass(frozen=True)
class SimulatorConfig(_Record):
    """
    The simulator's parameters in force, as it announces them on /crawler/config.

    Attributes:
        params: every body.*, friction.*, sim.* and frames.* parameter, flat (not to be
            changed).
    """

    params: dict

    RECORD: ClassVar[str] = 'simulator config'

    def to_dict(self) -> dict:
        """Return the JSON-able dict of /crawler/config."""
        return dict(self.params)

    @classmethod
    def from_dict(cls, document: Any) -> 'SimulatorConfig':
        """Read a config: an object whose keys are parameter names (ContractError if not)."""
        document = _mapping(document, 'the document', cls.RECORD)
        for key in document:
            if not isinstance(key, str) or '.' not in key:
                raise ContractError(f'{cls.RECORD}: {_shown(key)} is not a parameter name')
        return cls(document)


# -- /crawler/progress ----------------------------------------------------------------------

# (key, kind) of a cycle's status values, in the order the estimator writes them
_CYCLE_KEYS = (('cycle', int), ('t_start', float), ('t_end', float), ('measured', float),
               ('predicted', float), ('abs_error', float), ('rel_error', float),
               ('regime', str), ('equation', str), ('uncertainty', float),
               ('samples', int))
# the breather's identified ratio and the configured one, present as pairs or not at all
_IDENTIFIED = ('identified_alpha', 'configured_alpha', 'identified_beta', 'configured_beta')


@dataclass(frozen=True)
class CycleResult(_Record):
    """
    One closed cycle against the paper: a /crawler/progress status (docs/interfaces.md).

    Attributes:
        cycle: the global cycle number, from 1.
        t_start: the cycle's opening boundary [s].
        t_end: its closing boundary [s].
        measured: x(t_end) - x(t_start) [m].
        predicted: the paper's closed form, or the exact simulation [m].
        abs_error: abs(measured - predicted) [m].
        rel_error: abs_error / abs(predicted) (inf if predicted is 0 and measured is not).
        regime: the paper's regime of the stroke and friction.
        equation: the paper's equation number, or `simulation (paper: ...)`.
        uncertainty: the standard uncertainty of `measured` [m]; None if unknown (the
            wire's -1).
        samples: odometry samples the cycle was measured from.
        identified_alpha: alpha from a dry breather (3.15), else None.
        configured_alpha: the configured alpha beside it, else None.
        identified_beta: beta from a Newtonian breather (3.17), else None.
        configured_beta: the configured beta beside it, else None.
        stamp_ns: the closing boundary's exact stamp [ns] (the status's header stamp, not
            one of its values), None if not known.
    """

    cycle: int
    t_start: float
    t_end: float
    measured: float
    predicted: float
    abs_error: float
    rel_error: float
    regime: str
    equation: str
    uncertainty: Optional[float]
    samples: int
    identified_alpha: Optional[float] = None
    configured_alpha: Optional[float] = None
    identified_beta: Optional[float] = None
    configured_beta: Optional[float] = None
    stamp_ns: Optional[int] = None

    RECORD: ClassVar[str] = 'crawler/progress'
    STATUS: ClassVar[str] = RECORD  # the DiagnosticStatus's name

    def message(self) -> str:
        """Return the status's message: `cycle N: measured ... m, predicted ... m, (eq)`."""
        return (f'cycle {self.cycle}: measured {self.measured!r} m, predicted '
                f'{self.predicted!r} m, {self.equation}')

    def to_pairs(self) -> list:
        """Return the status's values: (key, string) pairs in the estimator's order."""
        pairs = []
        for key, kind in _CYCLE_KEYS:
            value = getattr(self, key)
            if key == 'uncertainty' and value is None:
                value = UNKNOWN_UNCERTAINTY
            pairs.append((key, _wire(value, kind)))
        return pairs + [(key, _wire(getattr(self, key))) for key in _IDENTIFIED
                        if getattr(self, key) is not None]

    @classmethod
    def from_pairs(cls, pairs: Pairs, stamp_ns: Optional[int] = None) -> 'CycleResult':
        """
        Read a /crawler/progress status's values.

        Args:
            pairs: the (key, value) string pairs, or a mapping of them.
            stamp_ns: the status's header stamp [ns], if known.

        Returns:
            The record; a negative `uncertainty` is None (unknown).

        Raises:
            ContractError: a key is missing or a value does not parse.
        """
        values = pairs_dict(pairs, cls.RECORD)
        fields = {}
        for key, kind in _CYCLE_KEYS:
            if kind is int:
                fields[key] = _parse_int(values, key, cls.RECORD)
            elif kind is str:
                fields[key] = _get(values, key, cls.RECORD)
            else:
                fields[key] = _parse_float(values, key, cls.RECORD,
                                           infinite=key == 'rel_error')
        if fields['uncertainty'] < 0.0:
            fields['uncertainty'] = None
        for key in _IDENTIFIED:
            fields[key] = _parse_optional_float(values, key, cls.RECORD)
        return cls(**fields, stamp_ns=stamp_ns)

    def to_dict(self) -> dict:
        """Return the JSON-able dict: the progress keys (uncertainty null if unknown)."""
        document = {key: getattr(self, key) for key, _ in _CYCLE_KEYS}
        document.update({key: getattr(self, key) for key in _IDENTIFIED
                         if getattr(self, key) is not None})
        if self.stamp_ns is not None:
            document['stamp_ns'] = self.stamp_ns
        return document

    def to_json(self, indent: Optional[int] = None) -> str:
        """Return the JSON text of `to_dict` (JSON has no inf: rel_error inf is null)."""
        document = self.to_dict()
        if math.isinf(document['rel_error']):
            document['rel_error'] = None
        return json.dumps(document, sort_keys=True, indent=indent, allow_nan=False)

    @classmethod
    def from_dict(cls, document: Any) -> 'CycleResult':
        """Read the dict of `to_dict` (ContractError if malformed)."""
        record = cls.RECORD
        document = _mapping(document, 'the document', record)
        fields = {}
        for key, kind in _CYCLE_KEYS:
            value = _get(document, key, record)
            if key == 'uncertainty':
                fields[key] = _optional_number(value, key, record)
            elif key == 'rel_error' and value is None:
                fields[key] = math.inf
            elif kind is int:
                fields[key] = _integer(value, key, record)
            elif kind is str:
                fields[key] = _text(value, key, record)
            else:
                fields[key] = _number(value, key, record, infinite=key == 'rel_error')
        for key in _IDENTIFIED:
            fields[key] = _optional_number(document.get(key), key, record)
        stamp = document.get('stamp_ns')
        return cls(**fields, stamp_ns=None if stamp is None else _integer(stamp, 'stamp_ns',
                                                                          record))


# -- /crawler/summary -----------------------------------------------------------------------

@dataclass(frozen=True)
class RunningSummary(_Record):
    """
    The running summary of the cycles with the latest prediction: /crawler/summary.

    Attributes:
        n: the count of cycles.
        mean: the mean of `measured` [m].
        std: its sample standard deviation (n - 1) [m].
        standard_error: the larger of std / sqrt(n) and the propagated uncertainty [m].
        predicted: the prediction [m].
        mean_error: mean - predicted [m].
        agrees: abs(mean_error) <= tolerance abs(predicted) + 1.96 standard_error.
        cycle_reported: the cycle of the progress status it goes with, None if not yet set.
    """

    n: int
    mean: float
    std: float
    standard_error: float
    predicted: float
    mean_error: float
    agrees: bool
    cycle_reported: Optional[int] = None

    RECORD: ClassVar[str] = 'crawler/summary'
    STATUS: ClassVar[str] = RECORD  # the DiagnosticStatus's name
    _FLOATS: ClassVar[tuple] = ('mean', 'std', 'standard_error', 'predicted', 'mean_error')

    def message(self) -> str:
        """Return the status's message: `N cycle(s): mean ..., predicted ...: agrees`."""
        return (f'{self.n} cycle(s): mean {self.mean!r} m, std {self.std!r} m, predicted '
                f'{self.predicted!r} m: ' + ('agrees' if self.agrees else 'does not agree'))

    def to_pairs(self) -> list:
        """Return the status's values: (key, string) pairs in the estimator's order."""
        pairs = [('n', _wire(self.n, int))]
        pairs += [(k, _wire(getattr(self, k))) for k in self._FLOATS]
        pairs.append(('agrees', _wire(self.agrees, bool)))
        if self.cycle_reported is not None:
            pairs.append(('cycle_reported', _wire(self.cycle_reported, int)))
        return pairs

    @classmethod
    def from_pairs(cls, pairs: Pairs) -> 'RunningSummary':
        """Read a /crawler/summary status's values (ContractError if malformed)."""
        values = pairs_dict(pairs, cls.RECORD)
        reported = (_parse_int(values, 'cycle_reported', cls.RECORD)
                    if 'cycle_reported' in values else None)
        return cls(_parse_int(values, 'n', cls.RECORD),
                   *(_parse_float(values, k, cls.RECORD) for k in cls._FLOATS),
                   agrees=_parse_bool(values, 'agrees', cls.RECORD), cycle_reported=reported)

    def to_dict(self) -> dict:
        """Return the JSON-able dict (cycle_reported null if not set)."""
        return {'n': self.n, **{k: getattr(self, k) for k in self._FLOATS},
                'agrees': self.agrees, 'cycle_reported': self.cycle_reported}

    @classmethod
    def from_dict(cls, document: Any) -> 'RunningSummary':
        """Read the dict of `to_dict` (ContractError if malformed)."""
        record = cls.RECORD
        document = _mapping(document, 'the document', record)
        reported = document.get('cycle_reported')
        read = _Fields(document, record)
        return cls(read(_integer, 'n'), *(read(_number, k) for k in cls._FLOATS),
                   agrees=read(_flag, 'agrees'),
                   cycle_reported=None if reported is None else _integer(
                       reported, 'cycle_reported', record))


# -- /crawler/twin/progress -----------------------------------------------------------------

@dataclass(frozen=True)
class TwinCycle(_Record):
    """
    A cycle's deviation from the twin: a /crawler/twin/progress status.

    Attributes:
        cycle: the cycle (`twin_cycle`).
        rms: the RMS of measured x minus the twin's, their mean difference removed [m]
            (`twin_rms`).
        samples: the measured samples compared (`twin_samples`).
        stamp_ns: the cycle's closing stamp [ns] (the header's), None if not known.
    """

    cycle: int
    rms: float
    samples: int
    stamp_ns: Optional[int] = None

    RECORD: ClassVar[str] = 'crawler/twin'
    STATUS: ClassVar[str] = RECORD  # the DiagnosticStatus's name

    def message(self) -> str:
        """Return the status's message: `cycle N: RMS deviation from the twin ... m`."""
        return f'cycle {self.cycle}: RMS deviation from the twin {self.rms!r} m'

    def to_pairs(self) -> list:
        """Return the status's values: twin_cycle, twin_rms, twin_samples."""
        return [('twin_cycle', _wire(self.cycle, int)), ('twin_rms', _wire(self.rms)),
                ('twin_samples', _wire(self.samples, int))]

    @classmethod
    def from_pairs(cls, pairs: Pairs, stamp_ns: Optional[int] = None) -> 'TwinCycle':
        """Read a /crawler/twin/progress status's values (ContractError if malformed)."""
        values = pairs_dict(pairs, cls.RECORD)
        samples = (_parse_int(values, 'twin_samples', cls.RECORD)
                   if 'twin_samples' in values else 0)
        return cls(_parse_int(values, 'twin_cycle', cls.RECORD),
                   _parse_float(values, 'twin_rms', cls.RECORD), samples, stamp_ns)

    def to_dict(self) -> dict:
        """Return the JSON-able dict: a row of `crawler run --json`'s `twin`."""
        return {'cycle': self.cycle, 'rms': self.rms, 'samples': self.samples}

    @classmethod
    def from_dict(cls, document: Any) -> 'TwinCycle':
        """Read the dict of `to_dict` (ContractError if malformed)."""
        record = cls.RECORD
        read = _Fields(_mapping(document, 'the document', record), record)
        return cls(read(_integer, 'cycle'), read(_number, 'rms'), read(_integer, 'samples'))


# -- /crawler/identified and `crawler identify --json` --------------------------------------

@dataclass(frozen=True)
class Coefficient:
    """One coefficient of the normalised law: its value and 95 % interval."""

    value: float
    low: float
    high: float

    # an interval this much narrower than max(|value|, 1) is the fit's rounding: exact
    EXACT: ClassVar[float] = 1e-9

    @property
    def exact(self) -> bool:
        """Tell whether the interval has no width (noiseless data): within EXACT."""
        return self.high - self.low <= self.EXACT * max(abs(self.value), 1.0)

    def shown(self) -> str:
        """Return `v [low, high]`, or `v (exact)` for an interval of no width."""
        if self.exact:
            return f'{self.value:.6g} (exact)'
        return f'{self.value:.6g} [{self.low:.6g}, {self.high:.6g}]'

    def to_dict(self) -> dict:
        """Return {'value', 'low', 'high'}."""
        return {'value': self.value, 'low': self.low, 'high': self.high}

    @classmethod
    def from_dict(cls, document: Any, name: str = 'coefficient') -> 'Coefficient':
        """Read {'value', 'low', 'high'} (ContractError if malformed)."""
        record = IdentifiedLaw.RECORD
        read = _Fields(_mapping(document, f'law.{name}', record), record, f'law.{name}.')
        return cls(*(read(_number, k, infinite=k == 'high') for k in ('value', 'low', 'high')))


@dataclass(frozen=True)
class NextExperiment:
    """
    The stroke whose cycles would shrink the widest interval most (docs/real-robot.md).

    Attributes:
        coefficient: the coefficient whose interval is the widest.
        cycles: how many cycles of the stroke.
        gait_type: its gait.type.
        amplitude: its gait.amplitude [m].
        period: its gait.period [s].
        sd_now: the coefficient's standard deviation now.
        sd_after: about what it would be after those cycles (linearised).
        uncertainty: the per-cycle uncertainty the odometry seen in the bags would give
            the stroke [m] (simulated); None if no odometry was seen.
        samples_per_cycle: odometry samples a cycle at the rate seen; None likewise.
        peak_rate: the stroke's fastest segment length rate [m/s]; None if not known.
        limits: what bounded the search, by name (`commands.max_rate` [m/s], ...,
            `odometry.rate` [Hz], `odometry.min_period` [s]); {} if nothing did.
    """

    coefficient: str
    cycles: int
    gait_type: str
    amplitude: float
    period: float
    sd_now: float
    sd_after: float
    uncertainty: Optional[float] = None
    samples_per_cycle: Optional[float] = None
    peak_rate: Optional[float] = None
    limits: dict = field(default_factory=dict)

    _OPTIONAL: ClassVar[tuple] = ('uncertainty', 'samples_per_cycle', 'peak_rate')

    def to_dict(self) -> dict:
        """Return the JSON-able dict, keyed as the parameters are (`gait.type`, ...)."""
        document = {'coefficient': self.coefficient, 'cycles': self.cycles,
                    'gait.type': self.gait_type, 'gait.amplitude': self.amplitude,
                    'gait.period': self.period, 'sd_now': self.sd_now,
                    'sd_after': self.sd_after}
        # what the hardware and the sensor said: only when known (older readers)
        document.update({k: getattr(self, k) for k in self._OPTIONAL
                         if getattr(self, k) is not None})
        if self.limits:
            document['limits'] = dict(self.limits)
        return document

    @classmethod
    def from_dict(cls, document: Any) -> 'NextExperiment':
        """Read the dict of `to_dict` (ContractError if malformed)."""
        record, key = IdentifiedLaw.RECORD, 'next_experiment'
        read = _Fields(_mapping(document, key, record), record, f'{key}.')
        limits = read(_mapping, 'limits', {})
        return cls(read(_text, 'coefficient'), read(_integer, 'cycles'),
                   read(_text, 'gait.type'),
                   *(read(_number, k) for k in ('gait.amplitude', 'gait.period', 'sd_now',
                                                'sd_after')),
                   *(read(_optional_number, k, None) for k in cls._OPTIONAL),
                   {name: _number(v, f'{key}.limits.{name}', record)
                    for name, v in limits.items()})


@dataclass(frozen=True)
class ModelScore:
    """
    One model of the comparison (core.comparison): how well it fits, with how much.

    Attributes:
        model: dry, newtonian or bingham.
        admitted: whether the data can say anything of it (else `reason` says why).
        coefficients: the coefficients the data determine, counted in the tests (the rank
            of the fit's Jacobian: bingham on strokes at two rates has 2).
        chi2: sum of (residual / uncertainty)^2 with the noise stated, else the residual sum
            of squares [m^2] (`Comparison.noise` says which); None if not admitted.
        identified: whether every coefficient is determined (it has intervals).
        reason: why it is not admitted, or not identified ('' otherwise).
    """

    model: str
    admitted: bool
    coefficients: int = 0
    chi2: Optional[float] = None
    identified: bool = False
    reason: str = ''

    def to_dict(self) -> dict:
        """Return the JSON-able dict."""
        return {'model': self.model, 'admitted': self.admitted,
                'coefficients': self.coefficients, 'chi2': self.chi2,
                'identified': self.identified, 'reason': self.reason}

    @classmethod
    def from_dict(cls, document: Any) -> 'ModelScore':
        """Read the dict of `to_dict` (ContractError if malformed)."""
        record, key = IdentifiedLaw.RECORD, 'comparison.models'
        read = _Fields(_mapping(document, key, record), record, f'{key}.')
        return cls(read(_text, 'model'), read(_flag, 'admitted'),
                   read(_integer, 'coefficients', 0), read(_optional_number, 'chi2', None),
                   read(_flag, 'identified', False), read(_text, 'reason', ''))


@dataclass(frozen=True)
class ModelTest:
    """
    One comparison of two models: the statistic, its 95 % threshold, the outcome.

    Attributes:
        model: the model tested (the one with fewer coefficients, if they differ).
        against: the model it is tested against.
        statistic: `chi2` (the drop in chi2, the noise stated) or `F` (the noise from
            the scatter, or stated but exceeded).
        value: the statistic's value.
        threshold: its 95 % quantile with `dof`.
        dof: the degrees of freedom: (extra coefficients,) for chi2, (extra, residual) for F.
        significant: value > threshold: `model` is rejected (nested), or the two differ.
    """

    model: str
    against: str
    statistic: str
    value: float
    threshold: float
    dof: tuple
    significant: bool

    def to_dict(self) -> dict:
        """Return the JSON-able dict."""
        return {'model': self.model, 'against': self.against, 'statistic': self.statistic,
                'value': self.value, 'threshold': self.threshold, 'dof': list(self.dof),
                'significant': self.significant}

    @classmethod
    def from_dict(cls, document: Any) -> 'ModelTest':
        """Read the dict of `to_dict` (ContractError if malformed)."""
        record, key = IdentifiedLaw.RECORD, 'comparison.tests'
        read = _Fields(_mapping(document, key, record), record, f'{key}.')
        dof = read(_list, 'dof')
        return cls(read(_text, 'model'), read(_text, 'against'), read(_text, 'statistic'),
                   read(_number, 'value', infinite=True), read(_number, 'threshold'),
                   tuple(_integer(d, f'{key}.dof', record) for d in dof),
                   read(_flag, 'significant'))


@dataclass(frozen=True)
class Separation:
    """
    The experiment that would tell models apart that fit the data equally.

    Attributes:
        models: the models it concerns.
        possible: whether any stroke the robot can run tells them apart.
        reason: why none can, or what tells them apart.
        params: the gait parameters of the stroke to run ({} if none).
        cycles: how many cycles (95 % power at the 5 % level), 0 if none.
        predicted: the displacement per cycle each fitted law predicts [m], by model.
        uncertainty: the per-cycle uncertainty expected [m]; None if not known.
    """

    models: tuple
    possible: bool
    reason: str
    params: dict = field(default_factory=dict)
    cycles: int = 0
    predicted: dict = field(default_factory=dict)
    uncertainty: Optional[float] = None

    def to_dict(self) -> dict:
        """Return the JSON-able dict."""
        return {'models': list(self.models), 'possible': self.possible, 'reason': self.reason,
                'params': dict(self.params), 'cycles': self.cycles,
                'predicted': dict(self.predicted), 'uncertainty': self.uncertainty}

    @classmethod
    def from_dict(cls, document: Any) -> 'Separation':
        """Read the dict of `to_dict` (ContractError if malformed)."""
        record, key = IdentifiedLaw.RECORD, 'comparison.separation'
        read = _Fields(_mapping(document, key, record), record, f'{key}.')
        models = read(_list, 'models')
        predicted = read(_mapping, 'predicted', {})
        return cls(tuple(_text(m, f'{key}.models', record) for m in models),
                   read(_flag, 'possible'), read(_text, 'reason'), read(_mapping, 'params', {}),
                   read(_integer, 'cycles', 0),
                   {m: _number(v, f'{key}.predicted.{m}', record) for m, v in predicted.items()},
                   read(_optional_number, 'uncertainty', None))


@dataclass(frozen=True)
class Comparison:
    """
    The models compared by their residuals, degrees of freedom counted (core.comparison).

    Attributes:
        verdict: the one line: which model the data prefer, or which fit equally.
        preferred: the model preferred; None when none is (they fit equally).
        equal: the models that fit equally (within the noise), () if none.
        noise: `stated` (each cycle's uncertainty) or `scatter` (the residuals').
        noise_scale: stated: the factor (>= 1) the uncertainties are scaled by, if the
            scatter exceeds them; scatter: the noise's standard deviation [m].
        residual_dof: cycles minus the largest model's coefficients.
        models: one ModelScore per model.
        tests: the ModelTests made.
        separation: what would tell the equal models apart; None if none are equal.
    """

    verdict: str
    preferred: Optional[str] = None
    equal: tuple = ()
    noise: str = 'stated'
    noise_scale: Optional[float] = None
    residual_dof: int = 0
    models: tuple = ()
    tests: tuple = ()
    separation: Optional[Separation] = None

    def to_pairs(self) -> list:
        """Return its status values: comparison (the verdict), preferred, fit_equally."""
        return [('comparison', self.verdict), ('preferred', self.preferred or ''),
                ('fit_equally', ' '.join(self.equal))]

    def to_dict(self) -> dict:
        """Return the JSON-able dict (`comparison` of `crawler identify --json`)."""
        return {'verdict': self.verdict, 'preferred': self.preferred,
                'equal': list(self.equal), 'noise': self.noise,
                'noise_scale': self.noise_scale, 'residual_dof': self.residual_dof,
                'models': [m.to_dict() for m in self.models],
                'tests': [t.to_dict() for t in self.tests],
                'separation': (self.separation.to_dict()
                               if self.separation is not None else None)}

    @classmethod
    def from_dict(cls, document: Any) -> 'Comparison':
        """Read the dict of `to_dict` (ContractError if malformed)."""
        record, key = IdentifiedLaw.RECORD, 'comparison'
        document = _mapping(document, key, record)
        read = _Fields(document, record, f'{key}.')
        lists = {name: read(_list, name, []) for name in ('equal', 'models', 'tests')}
        preferred, separation = document.get('preferred'), document.get('separation')
        return cls(
            read(_text, 'verdict'),
            None if preferred is None else _text(preferred, f'{key}.preferred', record),
            tuple(_text(m, f'{key}.equal', record) for m in lists['equal']),
            read(_text, 'noise', 'stated'), read(_optional_number, 'noise_scale', None),
            read(_integer, 'residual_dof', 0),
            tuple(ModelScore.from_dict(m) for m in lists['models']),
            tuple(ModelTest.from_dict(t) for t in lists['tests']),
            None if separation is None else Separation.from_dict(separation))


_BOUNDS = ('value', 'low', 'high')


@dataclass(frozen=True)
class IdentifiedLaw(_Record):
    """
    The friction law fitted to measured cycles, normalised (core.identify).

    `crawler identify --json` prints its dict; the estimator publishes it on
    /crawler/identified (without residuals and next experiment). A law not identifiable
    yet has no coefficients and says why in `reason`.

    Attributes:
        model: dry, newtonian or bingham.
        cycles: the cycles fitted.
        law: each coefficient of the normalised law, by name, in the fit's order.
        residual_rms: the RMS of the residuals [m]; None without a fit.
        residuals: measured minus fitted, per cycle [m].
        configured: the law configured in force, normalised alike, by name; None if not
            known.
        next_experiment: the stroke that would shrink the widest interval most; None if
            none was looked for or found.
        reason: why there is no fit ('' when there is one).
        comparison: every model the data admit, compared; None if not compared (the
            status carries only its verdict, preferred and equal).
    """

    model: str
    cycles: int
    law: dict = field(default_factory=dict)
    residual_rms: Optional[float] = None
    residuals: tuple = ()
    configured: Optional[dict] = None
    next_experiment: Optional[NextExperiment] = None
    reason: str = ''
    comparison: Optional[Comparison] = None

    RECORD: ClassVar[str] = 'crawler/identified'
    STATUS: ClassVar[str] = RECORD
    SORTED: ClassVar[bool] = False  # `crawler identify --json` keeps to_dict's order

    @property
    def fitted(self) -> bool:
        """Tell whether a fit exists: the law has coefficients."""
        return bool(self.law)

    def message(self) -> str:
        """Return the status's message: `<model>, N cycle(s): tau_minus v [low, high], ...`."""
        if not self.fitted:
            return f'{self.model}: not identifiable yet: {self.reason}'
        return f'{self.model}, {self.cycles} cycle(s): ' + ', '.join(
            f'{name} {c.shown()}' for name, c in self.law.items())

    def to_pairs(self) -> list:
        """
        Return the status's values as (key, string) pairs.

        Returns:
            model, cycles, and once fitted residual_rms, `<coefficient>.value`, `.low`,
            `.high` for each coefficient, then `<coefficient>.configured` for each; with a
            comparison, `comparison` (its verdict), `preferred` ('' if none) and
            `fit_equally` (the models, space-separated).
        """
        pairs = [('model', self.model), ('cycles', _wire(self.cycles, int))]
        if self.fitted:
            pairs.append(('residual_rms', _wire(self.residual_rms)))
            for name, coefficient in self.law.items():
                pairs += [(f'{name}.{k}', _wire(getattr(coefficient, k))) for k in _BOUNDS]
            pairs += [(f'{name}.configured', _wire(v))
                      for name, v in (self.configured or {}).items()]
        if self.comparison is not None:
            pairs += self.comparison.to_pairs()
        return pairs

    @classmethod
    def from_pairs(cls, pairs: Pairs, reason: str = '') -> 'IdentifiedLaw':
        """
        Read a /crawler/identified status's values.

        Args:
            pairs: the (key, value) string pairs, or a mapping of them.
            reason: the status's message, kept as the reason when there is no fit.

        Returns:
            The record (no residuals and no next experiment: the status has none; of the
            comparison only its verdict, preferred and equal).

        Raises:
            ContractError: a key is missing or a value does not parse.
        """
        record = cls.RECORD
        values = pairs_dict(pairs, record)
        bounds, configured = {}, {}
        for key in values:
            name, _, part = key.rpartition('.')
            if name and part in _BOUNDS:
                bounds.setdefault(name, {})[part] = _parse_float(values, key, record,
                                                                 infinite=part == 'high')
            elif name and part == 'configured':
                configured[name] = _parse_float(values, key, record)
        law = {name: Coefficient.from_dict(entry, name) for name, entry in bounds.items()}
        comparison = None
        if 'comparison' in values:
            comparison = Comparison(values['comparison'], values.get('preferred') or None,
                                    tuple(values.get('fit_equally', '').split()))
        return cls(_get(values, 'model', record), _parse_int(values, 'cycles', record), law,
                   _parse_float(values, 'residual_rms', record) if law else None,
                   configured=configured or None, reason='' if law else reason,
                   comparison=comparison)

    def to_dict(self) -> dict:
        """
        Return the JSON-able dict of `crawler identify --json`.

        Keys: model, law, cycles, residual_rms, residuals, next_experiment ({} if none),
        then configured if known, reason if there is no fit, comparison if compared.
        """
        document = {'model': self.model,
                    'law': {name: c.to_dict() for name, c in self.law.items()},
                    'cycles': self.cycles, 'residual_rms': self.residual_rms,
                    'residuals': list(self.residuals),
                    'next_experiment': (self.next_experiment.to_dict()
                                        if self.next_experiment is not None else {})}
        if self.configured is not None:
            document['configured'] = dict(self.configured)
        if not self.fitted:
            document['reason'] = self.reason
        if self.comparison is not None:
            document['comparison'] = self.comparison.to_dict()
        return document

    @classmethod
    def from_dict(cls, document: Any) -> 'IdentifiedLaw':
        """Read the dict of `to_dict` (ContractError if malformed)."""
        record = cls.RECORD
        document = _mapping(document, 'the document', record)
        read = _Fields(document, record)
        law = {name: Coefficient.from_dict(entry, name)
               for name, entry in read(_mapping, 'law', {}).items()}
        residuals = read(_list, 'residuals', [])
        configured = document.get('configured')
        following = document.get('next_experiment') or None
        comparison = document.get('comparison')
        return cls(
            model=read(_text, 'model'), cycles=read(_integer, 'cycles'), law=law,
            residual_rms=read(_optional_number, 'residual_rms', None),
            residuals=tuple(_number(r, 'residuals', record) for r in residuals),
            configured=None if configured is None else {
                name: _number(v, f'configured.{name}', record)
                for name, v in _mapping(configured, 'configured', record).items()},
            next_experiment=None if following is None else NextExperiment.from_dict(following),
            reason=read(_text, 'reason', ''),
            comparison=None if comparison is None else Comparison.from_dict(comparison))
