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
A sweep's Zarr store: one array per output over the axes, and the chunk record.

Layout (Zarr format 3, consolidated metadata; xarray.open_zarr reads it as a Dataset):

- one coordinate array per axis, named as in the spec (`friction.tau_minus`): a grid
  axis is a dimension of its own; Sobol axes share the dimension `sample`, the
  parameters of a zipped group the group's dimension (each with an index coordinate);
- one array per output over the dimensions, chunked as the sweep's tasks (grid.py);
- the chunk record: chunk_record over (chunk, field), one row per chunk in a file of its
  own, written atomically: writes (how often the chunk was stored: 1 when done, 0 when
  missing), run (the run that stored it: 1, 2, ...), time (when, Unix s), seconds (its
  compute time); and chunk_worker (host:pid of the process that computed it);
- attributes: spec (canonical JSON, compared on every rerun), spec_text (as given),
  crawler_ros_version, convention (the law's signs and units), outputs.

A chunk's outputs (and worker) are written together, then its record row, so a chunk
marked done is complete; a killed sweep loses at most the chunks in flight.
"""

import json
import os
import time
import warnings

from crawler_ros.sweep import grid
from crawler_ros.sweep import outputs as registry
from crawler_ros.sweep.spec import difference, Spec, SpecError
import numpy as np

CONVENTION = (
    'law (2.1): the force per unit current length on a point moving at v is '
    'f = tau_minus - mu_minus v for v < 0, f in [-tau_plus, tau_minus] at v = 0, '
    'f = -tau_plus - mu_plus v for v > 0; x1 is the left end, displacements are positive '
    'towards +x; the orientation (3.13) is not assumed (a law with tau_minus < tau_plus '
    'is swept as given). Units: m, s, m/s; tau in N/m, mu in N s/m^2.')
FIELDS = ('writes', 'run', 'time', 'seconds')     # the columns of chunk_record


def version() -> str:
    """Return the installed crawler_ros version."""
    from importlib.metadata import PackageNotFoundError, version as of
    try:
        return of('crawler_ros')
    except PackageNotFoundError:
        return 'unknown'


class Store:
    """An open sweep store: the record of its chunks and a writer of finished ones."""

    def __init__(self, path: str, spec: Spec, group):
        self.path, self.spec, self.group = path, spec, group
        self.block = grid.chunk_shape(spec.shape, spec.chunk)
        self.chunks = grid.count(spec.shape, self.block)
        self.record = group['chunk_record'][:]
        self.run = int(np.max(self.record[:, FIELDS.index('run')], initial=0)) + 1
        self.arrays = {name: group[name] for name in registry.stored(spec.outputs)}

    def writes(self) -> np.ndarray:
        """Return how often each chunk was stored (0: missing)."""
        return self.record[:, FIELDS.index('writes')].astype(int)

    def missing(self) -> list:
        """Return the indices of the chunks not stored yet, in order."""
        return np.flatnonzero(self.writes() == 0).tolist()

    def write(self, result: dict) -> None:
        """Store one chunk's outputs (evaluate.evaluate_chunk's result), then its record."""
        from zarr.core.sync import sync
        index, region = result['index'], result['region']
        row = np.array([self.record[index, 0] + 1, self.run, time.time(), result['seconds']])
        sync(_together([(self.arrays[name], region, values)
                        for name, values in result['outputs'].items()]
                       + [(self.group['chunk_worker'], index, result['worker'])]))
        # last, one file: the chunk is done
        sync(_together([(self.group['chunk_record'], index, row)]))
        self.record[index] = row


async def _together(writes) -> None:
    """Write (array, region, values) concurrently: one round trip to the store, not one each."""
    import asyncio
    await asyncio.gather(*(array._async_array.setitem(region, values)
                           for array, region, values in writes))


def check_existing(path: str, spec: Spec) -> bool:
    """Return whether `path` holds this sweep already; SpecError if it holds another."""
    if not os.path.exists(path):
        return False
    attributes = _attributes(path)
    if 'spec' not in attributes:
        raise SpecError(f'--out {path} exists and is not a crawler sweep store')
    stored = json.loads(attributes['spec'])
    field = difference(stored, spec.canonical())
    if field:
        raise SpecError(f'--out {path} holds another sweep: the spec differs at {field} '
                        '(give another --out, or the same spec)')
    if attributes.get('crawler_ros_version') != version():
        raise SpecError(f'--out {path} was written by crawler_ros '
                        f'{attributes.get("crawler_ros_version")}, this is {version()}')
    return True


def _attributes(path: str) -> dict:
    import zarr
    try:
        return dict(zarr.open_group(path, mode='r').attrs)
    except (FileNotFoundError, ValueError, KeyError, OSError,
            zarr.errors.GroupNotFoundError) as error:
        raise SpecError(f'--out {path} exists and is not a Zarr store ({type(error).__name__})'
                        ) from None


def open_store(path: str, spec: Spec) -> Store:
    """Open the sweep's store at `path`, creating it first if it does not exist."""
    import zarr
    if not check_existing(path, spec):
        _create(path, spec)
    try:
        return Store(path, spec, zarr.open_group(path, mode='r+', use_consolidated=False))
    except KeyError as error:
        raise SpecError(f'--out {path}: the store lacks {error} (stopped while it was being '
                        'created?): remove it and run again') from None


def _create(path: str, spec: Spec) -> None:
    import zarr
    block = grid.chunk_shape(spec.shape, spec.chunk)
    names = registry.stored(spec.outputs)
    root = zarr.open_group(path, mode='w-', zarr_format=3, attributes={
        'spec': spec.canonical_json(), 'spec_text': spec.text,
        'crawler_ros_version': version(), 'convention': CONVENTION,
        'outputs': list(names), 'title': 'crawler sweep'})
    for axis in spec.axes:
        _array(root, axis.name, axis.values, (axis.dim,),
               {'spacing': axis.kind, 'long_name': axis.name})
    for dim, size in zip(spec.dims, spec.shape):
        if dim not in {a.name for a in spec.axes}:     # Sobol samples, a zipped group
            _array(root, dim, np.arange(size), (dim,), {'spacing': 'index'})
    # the axes that share a dimension: xarray reads them as coordinates by this attribute
    joint = ' '.join(a.name for a in spec.axes if a.joint)
    for name in names:
        output = registry.OUTPUTS[name]
        attributes = {'units': output.units, 'long_name': output.description}
        if joint:
            attributes['coordinates'] = joint
        root.create_array(name, shape=spec.shape, chunks=block, dtype=output.dtype,
                          fill_value=output.fill, dimension_names=spec.dims,
                          attributes=attributes)
    count = grid.count(spec.shape, block)
    root.create_array('chunk_record', shape=(count, len(FIELDS)), chunks=(1, len(FIELDS)),
                      dtype='f8', fill_value=0.0, dimension_names=('chunk', 'field'),
                      attributes={'long_name': 'per chunk: writes, run, time [Unix s], '
                                  'compute seconds'})
    _array(root, 'field', np.array(FIELDS), ('field',), {'long_name': 'chunk_record columns'})
    root.create_array('chunk_worker', shape=(count,), chunks=(1,), dtype=str, fill_value='',
                      dimension_names=('chunk',))
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')     # consolidated metadata is a Zarr 3 extension
        zarr.consolidate_metadata(path)


def _array(root, name: str, values, dims: tuple, attributes: dict) -> None:
    values = np.asarray(values)
    dtype = str if values.dtype.kind in 'US' else values.dtype
    array = root.create_array(name, shape=values.shape, chunks=values.shape or (1,),
                              dtype=dtype, dimension_names=dims, attributes=attributes)
    array[...] = values
