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
A sweep's spec: its axes over schema parameters, its fixed parameters and its outputs.

SPEC.yaml (docs/sweep.md):

    params: config/crawler.yaml      # fixed parameters (optional; relative to SPEC.yaml)
    set: {gait.type: square_wave}    # fixed overrides (optional), as `--set`
    axes:
      friction.tau_minus: {linspace: [1.0, 5.0, 50]}
      gait.amplitude: {logspace: [-3, -1, 40]}
      body.segments: [10, 20]        # a list
      law:                           # parameters varying together, one dimension `law`
        friction.tau_minus: [1.0, 0.0, 1.0]
        friction.mu_minus: [0.0, 4.0, 2.0]
      friction.mu_plus: {sobol: [0.0, 2.0]}    # quasi-random, needs `samples`
    samples: 1024                    # Sobol points (a power of two)
    seed: 0                          # Sobol scrambling seed (default 0)
    outputs: [displacement, speed, predicted]
    chunk: 10000                     # points per task (default 10000)

Every value is checked by the parameter schema (core/params.py) and every combination of
the stroke's parameters the grid can reach by the stroke's own rules, before anything is
written. A refusal is one SpecError line naming the field.
"""

from dataclasses import dataclass
import itertools
import json
import math
import os
from typing import Any

from crawler_ros.core import params as schema
from crawler_ros.sweep import outputs as registry
import numpy as np

FRICTION = ('friction.tau_minus', 'friction.tau_plus', 'friction.mu_minus', 'friction.mu_plus')
# parameters a cycle's displacement does not depend on
NOT_SWEPT = {'gait.cycles', 'gait.wait_readers'}
KINDS = ('linspace', 'logspace', 'list', 'sobol')
SAMPLE = 'sample'   # the dimension of the Sobol axes
KEYS = ('params', 'set', 'axes', 'samples', 'seed', 'outputs', 'chunk')
DEFAULT_CHUNK = 10000
# the stroke is built at every combination of these many values or fewer per axis
_CORNERS = 2


class SpecError(schema.ParamError):
    """A spec that cannot be swept; the message names the field."""


@dataclass(frozen=True)
class Axis:
    """One swept parameter: its grid (or Sobol) values, and how they were asked for."""

    name: str
    kind: str            # linspace | logspace | list | sobol | zip
    values: np.ndarray   # float64, int64 or str, one per coordinate (or per Sobol sample)
    args: tuple          # as canonical JSON: [start, stop, n], the list, [low, high]
    dim: str             # its own name; `sample` (Sobol); the group's name (zip)

    @property
    def joint(self) -> bool:
        """Return whether the axis shares its dimension with others (Sobol, zip)."""
        return self.dim != self.name


@dataclass(frozen=True)
class Spec:
    """A checked sweep: fixed parameters, grid and Sobol axes, outputs, points per chunk."""

    fixed: dict          # every friction.*, gait.*, body.* parameter not on an axis
    axes: tuple          # of Axis, grid axes in spec order, then the Sobol ones
    outputs: tuple       # names in the output registry, in spec order
    samples: int         # Sobol points (0: no Sobol axis)
    seed: int
    chunk: int           # target points per task
    text: str = ''       # the spec as given

    @property
    def dims(self) -> tuple:
        """Return the store's dimensions, in spec order (`sample` last)."""
        return tuple(dict.fromkeys(a.dim for a in self.axes))

    @property
    def shape(self) -> tuple:
        """Return the number of values along each dimension."""
        sizes = {a.dim: len(a.values) for a in self.axes}
        return tuple(sizes[d] for d in self.dims)

    @property
    def points(self) -> int:
        """Return the number of points of the sweep."""
        return math.prod(self.shape)

    def canonical(self) -> dict:
        """Return the spec as compared and stored: values, not paths (JSON-ready)."""
        return {'fixed': dict(sorted(self.fixed.items())),
                'axes': {a.name: {a.kind: _jsonable(a.args)} if a.kind != 'zip' else
                         {'zip': a.dim, 'list': _jsonable(a.args)} for a in self.axes},
                'samples': self.samples, 'seed': self.seed,
                'outputs': list(self.outputs), 'chunk': self.chunk}

    def canonical_json(self) -> str:
        """Return canonical() as one JSON string (the store's `spec` attribute)."""
        return json.dumps(self.canonical(), sort_keys=False)


def _jsonable(value):
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def difference(stored: dict, given: dict, prefix: str = '') -> str:
    """Return the first field where two canonical specs differ, or '' if they are equal."""
    for key in list(stored) + [k for k in given if k not in stored]:
        name = f'{prefix}{key}'
        if key not in stored or key not in given:
            return name
        a, b = stored[key], given[key]
        if isinstance(a, dict) and isinstance(b, dict):
            inner = difference(a, b, name + '.')
            if inner:
                return inner
        elif a != b:
            return name
    return ''


def load(path: str) -> Spec:
    """Read and check SPEC.yaml; SpecError names the field that cannot be used."""
    try:
        document, text = schema.read_yaml(path, 'spec')
    except schema.ParamError as error:
        raise SpecError(str(error)) from None
    return parse(document, os.path.dirname(os.path.abspath(path)), text)


def parse(document: Any, base: str = '.', text: str = '') -> Spec:
    """Check a spec's parsed YAML; relative `params` paths are relative to `base`."""
    if not isinstance(document, dict):
        raise SpecError('spec: expected a mapping with axes and outputs')
    unknown = [str(k) for k in document if k not in KEYS]
    if unknown:
        raise SpecError(f'spec: unknown key {unknown[0]!r} (expected {", ".join(KEYS)})')
    fixed = _fixed(document, base)
    samples, seed = _sobol_settings(document)
    axes = _axes(document.get('axes'), samples, seed)
    if any(a.kind == 'sobol' for a in axes) != (samples > 0):
        raise SpecError('samples: give it with a sobol axis, and only then' if samples
                        else 'samples: a sobol axis needs samples (a power of two)')
    names = {a.name for a in axes}
    fixed = {k: v for k, v in fixed.items() if k not in names and _sweepable(k)}
    spec = Spec(fixed=fixed, axes=axes, outputs=_outputs(document.get('outputs')),
                samples=samples, seed=seed, chunk=_chunk(document.get('chunk', DEFAULT_CHUNK)),
                text=text)
    check_combinations(spec)
    return spec


def _sweepable(name: str) -> bool:
    return name.split('.')[0] in ('friction', 'gait', 'body') and name not in NOT_SWEPT


def _fixed(document, base: str) -> dict:
    overrides = {}
    if document.get('params') is not None:
        path = document['params']
        if not isinstance(path, str):
            raise SpecError(f'params: expected a file name, got {path!r}')
        overrides.update(schema.load_file(os.path.join(base, path)))
    given = document.get('set') or {}
    if not isinstance(given, dict):
        raise SpecError(f'set: expected a mapping of parameter: value, got {given!r}')
    for name, value in given.items():
        overrides[str(name)] = _value(f'set.{name}', str(name), value)
    # checked one by one here; together with the axes' values by check_combinations
    return dict(schema.DEFAULTS, **overrides)


def _value(field: str, name: str, value):
    """Check one value for parameter `name`; an int is taken for a double, as `--set` does."""
    if name not in schema.SPECS:
        raise SpecError(f'{field}: unknown parameter {name!r}')
    if isinstance(schema.SPECS[name].default, float) and type(value) is int:
        value = float(value)
    try:
        return schema.check_value(name, value)
    except schema.ParamError as error:
        raise SpecError(f'{field}: {error}') from None


def _sobol_settings(document):
    samples = document.get('samples', 0)
    if type(samples) is not int or samples < 0 or (samples & (samples - 1)):
        raise SpecError(f'samples: expected a power of two (Sobol balance), got {samples!r}')
    seed = document.get('seed', 0)
    if type(seed) is not int or seed < 0:
        raise SpecError(f'seed: expected an integer >= 0, got {seed!r}')
    return samples, seed


def _axes(given, samples: int, seed: int) -> tuple:
    if not isinstance(given, dict) or not given:
        raise SpecError('axes: expected a mapping of at least one parameter to its values')
    grid, sobol = [], []
    for name, how in given.items():
        name = str(name)
        if name not in schema.SPECS and isinstance(how, dict) and how and all(
                str(k) in schema.SPECS for k in how):
            grid += _zip_axes(name, how)
            continue
        _sweep_parameter(f'axes.{name}', name)
        kind, args = _kind(f'axes.{name}', how)
        if kind == 'sobol':
            sobol.append((name, args))
        else:
            grid.append(_grid_axis(f'axes.{name}', name, kind, args))
    axes = grid + _sobol_axes(sobol, samples, seed)
    names = [a.name for a in axes]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise SpecError(f'axes.{twice[0]}: on two axes')
    dims = [a.dim for a in axes if not a.joint]
    clash = [d for d in dims if d == SAMPLE or d in {a.dim for a in axes if a.joint}]
    if clash:
        raise SpecError(f'axes.{clash[0]}: a dimension of that name exists already')
    return tuple(axes)


def _sweep_parameter(field: str, name: str) -> None:
    if name not in schema.SPECS:
        raise SpecError(f'{field}: unknown parameter {name!r}')
    if not _sweepable(name):
        raise SpecError(f'{field}: not a sweep parameter (friction.*, gait.*, body.*, '
                        'but not gait.cycles or gait.wait_readers)')


def _zip_axes(group: str, members: dict) -> list:
    """Parameters that vary together along the dimension `group`: equal-length lists."""
    if not group.isidentifier() or group == SAMPLE:
        raise SpecError(f'axes.{group}: a group of parameters needs a plain name (not '
                        f'{SAMPLE!r})')
    axes, length = [], None
    for name, values in members.items():
        name, field = str(name), f'axes.{group}.{name}'
        _sweep_parameter(field, name)
        if not isinstance(values, list):
            raise SpecError(f'{field}: expected a list, got {values!r}')
        axis = _grid_axis(field, name, 'list', values, unique=False)
        if length is not None and len(axis.values) != length:
            raise SpecError(f'{field}: {len(axis.values)} values, the group has {length}')
        length = len(axis.values)
        axes.append(Axis(name, 'zip', axis.values, axis.args, group))
    return axes


def _kind(field: str, how):
    if isinstance(how, list):
        return 'list', how
    if not isinstance(how, dict) or len(how) != 1 or next(iter(how)) not in KINDS:
        raise SpecError(f'{field}: expected a list or one of {{linspace: [start, stop, n]}}, '
                        '{logspace: [start, stop, n]}, {list: [...]}, {sobol: [low, high]}')
    kind, args = next(iter(how.items()))
    if not isinstance(args, list):
        raise SpecError(f'{field}: {kind} expects a list, got {args!r}')
    return kind, args


def _numbers(field: str, kind: str, args, count: int):
    if len(args) != count or not all(type(a) in (int, float) for a in args) or not all(
            math.isfinite(a) for a in args):
        shape = '[start, stop, n]' if count == 3 else '[low, high]'
        raise SpecError(f'{field}: {kind} expects {shape} of finite numbers, got {args!r}')


def _grid_axis(field: str, name: str, kind: str, args, unique: bool = True) -> Axis:
    expected = type(schema.SPECS[name].default)
    if kind == 'list':
        if expected is list:
            raise SpecError(f'{field}: a list-valued parameter cannot be an axis')
        values = [_value(f'{field}[{k}]', name, v) for k, v in enumerate(args)]
        if not values:
            raise SpecError(f'{field}: empty axis (no values)')
        if unique and len(set(values)) != len(values):
            raise SpecError(f'{field}: a value is given twice')
        array = np.array(values, dtype=str if expected is str else expected)
        return Axis(name, kind, array, tuple(values), name)
    if expected is not float:
        raise SpecError(f'{field}: {kind} needs a double parameter; give a list')
    _numbers(field, kind, args, 3)
    start, stop, count = args
    if type(count) is not int or count < 0:
        raise SpecError(f'{field}: {kind} n must be a whole number, got {count!r}')
    if count == 0:
        raise SpecError(f'{field}: empty axis (n = 0)')
    with np.errstate(over='ignore'):
        make = np.linspace if kind == 'linspace' else np.logspace
        values = make(float(start), float(stop), count)
    for k, v in enumerate(values):
        _value(f'{field}[{k}]', name, float(v))
    if len(np.unique(values)) != len(values):
        raise SpecError(f'{field}: the values are not distinct (start = stop with n > 1)')
    return Axis(name, kind, values, (float(start), float(stop), count), name)


def _sobol_axes(sobol, samples: int, seed: int) -> list:
    if not sobol:
        return []
    for name, args in sobol:
        field = f'axes.{name}'
        if not isinstance(schema.SPECS[name].default, float):
            raise SpecError(f'{field}: sobol needs a double parameter; give a list')
        _numbers(field, 'sobol', args, 2)
        if not args[0] < args[1]:
            raise SpecError(f'{field}: sobol expects low < high, got {args!r}')
        for bound in args:
            _value(field, name, float(bound))
    if samples == 0:
        return [Axis(name, 'sobol', np.empty(0), tuple(float(a) for a in args), SAMPLE)
                for name, args in sobol]
    from scipy.stats import qmc
    unit = qmc.Sobol(d=len(sobol), scramble=True, seed=seed).random(samples)
    axes = []
    for k, (name, (low, high)) in enumerate(sobol):
        values = float(low) + unit[:, k] * (float(high) - float(low))
        for j in (int(np.argmin(values)), int(np.argmax(values))):
            _value(f'axes.{name}', name, float(values[j]))
        axes.append(Axis(name, 'sobol', values, (float(low), float(high)), SAMPLE))
    return axes


def _outputs(given) -> tuple:
    if given is None:
        return ('displacement',)
    if not isinstance(given, list) or not given:
        raise SpecError('outputs: expected a non-empty list of output names')
    for k, name in enumerate(given):
        if name not in registry.OUTPUTS:
            raise SpecError(f'outputs[{k}]: unknown output {name!r} (expected '
                            f'{", ".join(registry.OUTPUTS)})')
    if len(set(given)) != len(given):
        raise SpecError('outputs: an output is named twice')
    return tuple(given)


def _chunk(value) -> int:
    if type(value) is not int or not 1 <= value <= 10_000_000:
        raise SpecError(f'chunk: expected points per task, 1 to 10^7, got {value!r}')
    return value


def check_combinations(spec: Spec) -> None:
    """
    Refuse a spec whose grid reaches a point the schema's cross-field rules refuse.

    The stroke's rules (delta != 0, L + delta > 0, delta < L, ...) are each on one value or
    linear in each parameter, so a grid breaks one iff it breaks it at some value of one
    dimension with the others at their ends: those combinations are built (a Sobol
    dimension at its extreme samples only). The law is refused where all four
    coefficients can be zero together (footnote 1).
    """
    stroke = [a for a in spec.axes if a.name not in FRICTION]
    dims = list(dict.fromkeys(a.dim for a in stroke))
    members = {d: [a for a in stroke if a.dim == d] for d in dims}
    ends = {d: _end_rows(members[d]) for d in dims}
    for d in dims:
        rows = ends[d] if d == SAMPLE else range(len(members[d][0].values))
        others = [e for e in dims if e != d]
        for row in rows:
            for corner in itertools.product(*(ends[e] for e in others)):
                picks = dict(zip(others, corner), **{d: row})
                _build(spec.fixed, [(a, a.values[picks[a.dim]]) for a in stroke])
    if not dims:
        _build(spec.fixed, [])
    _check_law(spec)


def _end_rows(axes) -> list:
    """Return the rows of a dimension where one of its parameters is at an end."""
    size = len(axes[0].values)
    if size <= _CORNERS or any(a.values.dtype.kind in 'US' for a in axes):
        return list(range(size))
    rows = set()
    for axis in axes:
        rows.update((int(np.argmin(axis.values)), int(np.argmax(axis.values))))
    return sorted(rows)


def _build(fixed: dict, pairs) -> None:
    params = dict(schema.DEFAULTS)
    params.update(fixed)
    pairs = [(a, v.item() if isinstance(v, np.generic) else v) for a, v in pairs]
    params.update({a.name: v for a, v in pairs})
    try:
        schema.build_stroke(params)
    except schema.ParamError as error:
        where = ', '.join(f'{a.name} = {v!r}' for a, v in pairs)
        field = f'axes ({where})' if where else 'fixed parameters'
        raise SpecError(f'{field}: {error}') from None


def _check_law(spec: Spec) -> None:
    by_name = {a.name: a for a in spec.axes}
    joint = {}
    for name in FRICTION:
        axis = by_name.get(name)
        if axis is None:
            if spec.fixed[name] != 0.0:
                return
        elif not axis.joint:
            if not np.any(axis.values == 0.0):
                return
        else:
            joint.setdefault(axis.dim, []).append(axis.values == 0.0)
    for masks in joint.values():
        if not np.any(np.all(masks, axis=0)):
            return
    raise SpecError(f'axes: {", ".join(FRICTION)} can all be 0 at once: no interaction with '
                    'the substrate (footnote 1)')
