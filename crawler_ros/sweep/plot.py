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
`crawler sweep plot`: one output of a stored sweep over two of its axes, as a map.

In the style of the paper's Fig. 7 and Table 2 (and `crawler paper`'s table2.png): a
regime (or sign) is drawn as regions of flat colour with their boundaries; a share of the
period (at rest, stuck) on a scale from 0 to 1; a displacement, speed or difference on a
diverging scale centred at zero, with the zero line of a displacement, speed or prediction
(the sign boundary). An output is blank where its mask is 0 (`predicted` and `difference`
where no closed form holds, the simulated regime and shares at rest where the stroke is not
a square wave). Where the store holds the mask
`admissible`, its boundary (where the closed form stops holding) is drawn dashed. Chunks
not stored yet are left blank.
"""

import os
from typing import Iterable, Optional

from crawler_ros.core import params as schema
from crawler_ros.sweep import outputs as registry
import numpy as np

# outputs whose zero line is the direction of crawling changing (not a difference's rounding)
SIGNED = ('displacement', 'speed', 'predicted', 'efficiency')
SHARES = ('rest_undeformed', 'rest_deformed', 'stick_fraction')    # in [0, 1]
CATEGORIES = {
    'regime': ([0, 1, 2], ['none (Table 2 blank)', 'stick-slip', 'sliding'],
               ['#e5e5e5', '#c6dbef', '#fdd0a2']),
    'simulated_regime': ([0, 1, 2], ['none (mixed motion)', 'stick-slip', 'sliding'],
                         ['#e5e5e5', '#c6dbef', '#fdd0a2']),
    'classified': ([0, 1], ['not a square wave', 'square wave'], ['#f7f7f7', '#c7e9c0']),
    'sign': ([-1, 0, 1], ['negative', 'zero', 'positive'], ['#92c5de', '#f7f7f7', '#f4a582']),
    'admissible': ([0, 1], ['no closed form', 'closed form holds'], ['#e5e5e5', '#c7e9c0']),
}


def draw(path: str, x: str, y: str, z: str, out: Optional[str] = None,
         at: Iterable[str] = ()) -> str:
    """Draw output z of the store at `path` over axes x and y into a PNG; return its path."""
    dataset = _open(path)
    for flag, name in (('--x', x), ('--y', y)):
        if not name or name not in dataset.coords:
            raise schema.ParamError(f'{flag}: expected an axis or dimension of {path} '
                                    f'({", ".join(_axes(dataset))}), got {name!r}')
    if x == y:
        raise schema.ParamError(f'--y: the same axis as --x ({x})')
    dim_x, dim_y = dataset[x].dims[0], dataset[y].dims[0]
    if (dim_x != x or dim_y != y) and dim_x != dim_y:
        shared = x if dim_x != x else y
        raise schema.ParamError(f'--x, --y: {shared} shares the dimension '
                                f'{dataset[shared].dims[0]} with other axes: draw it against '
                                'an axis of the same dimension, or draw the dimension')
    if not z or z not in dataset.data_vars or z not in registry.OUTPUTS:
        stored = [v for v in dataset.data_vars if v in registry.OUTPUTS]
        raise schema.ParamError(f'--z: expected an output of {path} ({", ".join(stored)}), '
                                f'got {z!r}')
    chosen = _selection(dataset, (x, y), at)
    frame = dataset.isel(chosen)
    out = out or os.path.splitext(os.path.normpath(path))[0] + f'_{z}.png'
    figure = _figure(frame, dataset, x, y, z, chosen)
    try:
        figure.savefig(out, dpi=130)
    except OSError as error:
        raise schema.ParamError(f'--out: cannot write {out}: {error.strerror}') from None
    return out


def _open(path: str):
    import xarray as xr
    if not path:
        raise schema.ParamError('plot: name the RESULT.zarr to draw')
    try:
        dataset = xr.open_zarr(path)
    except (FileNotFoundError, ValueError, KeyError, OSError) as error:
        raise schema.ParamError(f'{path}: not a sweep store ({type(error).__name__})') from None
    if 'spec' not in dataset.attrs:
        raise schema.ParamError(f'{path}: not a crawler sweep store')
    return dataset


def _axes(dataset) -> list:
    return list(dataset.coords)


def _selection(dataset, drawn: tuple, at) -> dict:
    """Return {dim: index} of every dimension not drawn: --at NAME=VALUE (nearest), else 0."""
    wanted = {}
    for text in at:
        name, sep, raw = text.partition('=')
        if not sep or name not in dataset.coords or name in drawn:
            raise schema.ParamError(f'--at: expected NAME=VALUE for an axis not drawn, got '
                                    f'{text!r}')
        wanted[name] = raw
    drawn_dims = {dataset[n].dims[0] for n in drawn}
    chosen = {}
    for dim in dataset[next(v for v in dataset.data_vars if v in registry.OUTPUTS)].dims:
        if dim in drawn_dims:
            continue
        values = dataset[dim].values
        if dim in wanted:
            chosen[dim] = _nearest(dim, values, wanted[dim])
        else:
            chosen[dim] = 0
    return chosen


def _nearest(name: str, values, raw: str) -> int:
    if values.dtype.kind in 'UTO':
        matches = np.flatnonzero(values.astype(str) == raw)
        if not len(matches):
            raise schema.ParamError(f'--at {name}: no value {raw!r}')
        return int(matches[0])
    try:
        return int(np.argmin(np.abs(values - float(raw))))
    except ValueError:
        raise schema.ParamError(f'--at {name}: expected a number, got {raw!r}') from None


def _values(frame, z: str) -> np.ndarray:
    """Return z as floats, NaN where its chunk is not stored (the fill value)."""
    data = np.asarray(frame[z].values)
    fill = registry.OUTPUTS[z].fill
    out = data.astype(float)
    if data.dtype.kind in 'iu':
        out[data == fill] = np.nan
    return out


def _figure(frame, dataset, x: str, y: str, z: str, chosen: dict):
    from crawler_ros.paper.output import pyplot
    plt = pyplot()
    figure, axes = plt.subplots(figsize=(7.4, 5.6), constrained_layout=True)
    scattered = frame[x].dims == frame[y].dims
    if scattered:
        _scatter(axes, figure, frame, x, y, z)
    else:
        _map(axes, figure, frame.transpose(y, x, ...), x, y, z)
    for name, log in ((x, axes.set_xscale), (y, axes.set_yscale)):
        if dataset[name].attrs.get('spacing') == 'logspace':
            log('log')
    axes.set_xlabel(_label(dataset, x))
    axes.set_ylabel(_label(dataset, y))
    fixed = ', '.join(f'{d} = {dataset[d].values[i]!s}' for d, i in chosen.items()
                      if d in dataset.coords)
    writes = (dataset['chunk_record'].sel(field='writes').values
              if 'chunk_record' in dataset else None)
    stored = '' if writes is None else f'; {int((writes > 0).sum())}/{len(writes)} chunks stored'
    axes.set_title(f'{z} [{registry.OUTPUTS[z].units}] over {x} and {y}'
                   + (f'\n{fixed}' if fixed else '') + stored, fontsize=9)
    return figure


def _label(dataset, name: str) -> str:
    described = schema.SPECS.get(name)
    return f'{name}: {described.description}' if described else name


def _masked(frame, z: str) -> np.ndarray:
    """Return z as floats, NaN where its chunk is not stored or its mask is 0 (blank)."""
    values = _values(frame, z)
    mask = registry.MASKS.get(z)
    if mask in frame:
        values[_values(frame, mask) != 1.0] = np.nan
    return values


def _map(axes, figure, frame, x: str, y: str, z: str) -> None:
    xs, ys, values = frame[x].values, frame[y].values, _masked(frame, z)
    if z in CATEGORIES:
        codes, names, colours = CATEGORIES[z]
        _categorical(axes, xs, ys, values, codes, names, colours)
    else:
        _diverging(axes, figure, xs, ys, values, z)
    if 'admissible' in frame and z != 'admissible':
        mask = _values(frame, 'admissible')
        if np.nanmin(mask, initial=1.0) < 1.0 <= np.nanmax(mask, initial=0.0):
            axes.contour(xs, ys, mask, levels=[0.5], colors='k', linestyles='--',
                         linewidths=1.3)
            axes.plot([], [], 'k--', label='admissibility boundary (closed form holds on '
                      'one side)')
            axes.legend(loc='upper right', fontsize=8)


def _categorical(axes, xs, ys, values, codes, names, colours) -> None:
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch
    index = np.full(values.shape, np.nan)
    for k, code in enumerate(codes):
        index[values == code] = k
    axes.pcolormesh(xs, ys, index, cmap=ListedColormap(colours), vmin=-0.5,
                    vmax=len(codes) - 0.5, shading='nearest', rasterized=True)
    for k in range(len(codes) - 1):
        if np.any(index <= k) and np.any(index > k):
            axes.contour(xs, ys, np.where(np.isnan(index), np.nan, index > k), levels=[0.5],
                         colors='k', linewidths=1.1)
    handles = [Patch(color=c, label=n) for c, n, code in zip(colours, names, codes)
               if np.any(values == code)]
    figure = axes.get_figure()
    figure.legend(handles=handles, loc='outside lower center', ncol=len(handles))


def _diverging(axes, figure, xs, ys, values, z: str) -> None:
    mesh = axes.pcolormesh(xs, ys, values, shading='nearest', rasterized=True,
                           **_scale(values, z))
    figure.colorbar(mesh, ax=axes, label=f'{z} [{registry.OUTPUTS[z].units}]')
    finite = values[np.isfinite(values)]
    if z in SIGNED and finite.size and finite.min() < 0.0 < finite.max():
        axes.contour(xs, ys, values, levels=[0.0], colors='k', linewidths=1.3)
        axes.plot([], [], 'k-', label=f'{z} = 0 (sign boundary)')
        axes.legend(loc='upper left', fontsize=8)


def _scale(values, z: str) -> dict:
    """Return the colour scale: [0, 1] for a share of the period, else centred at zero."""
    from matplotlib.colors import Normalize, TwoSlopeNorm
    if z in SHARES:
        return {'cmap': 'viridis', 'norm': Normalize(0.0, 1.0)}
    finite = values[np.isfinite(values)]
    extent = (float(np.max(np.abs(finite))) if finite.size else 1.0) or 1.0
    return {'cmap': 'RdBu_r', 'norm': TwoSlopeNorm(0.0, -extent, extent)}


def _scatter(axes, figure, frame, x: str, y: str, z: str) -> None:
    values = _masked(frame, z)
    xs, ys = frame[x].values, frame[y].values
    if z in CATEGORIES:
        codes, names, colours = CATEGORIES[z]
        for code, name, colour in zip(codes, names, colours):
            chosen = values == code
            if chosen.any():
                axes.scatter(xs[chosen], ys[chosen], s=9, color=colour, label=name,
                             edgecolors='k', linewidths=0.2)
        axes.legend(loc='upper right', fontsize=8)
        return
    points = axes.scatter(xs, ys, c=values, s=9, **_scale(values, z))
    figure.colorbar(points, ax=axes, label=f'{z} [{registry.OUTPUTS[z].units}]')
