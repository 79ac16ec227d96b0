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
`crawler sweep` in this process: the spec, every refusal, the store, the plot.

Every bad input gets exit 2, one line on stderr that names the field, and nothing
written. The store's values are checked against the core (schedule.Schedule through
batch.step for displacements, theory.predict for the closed form), not against the
evaluator itself, and the default dry breather's displacements against (3.15) to 1e-12.
"""

import json
import os

from crawler_ros.cli import main
from crawler_ros.core import metrics
from crawler_ros.core import params as schema
from crawler_ros.core.friction import Friction
from crawler_ros.core.schedule import cycle_displacements, Schedule
from crawler_ros.core.theory import eq_3_15, predict
from crawler_ros.sweep import grid
from crawler_ros.sweep import spec as specs
from crawler_ros.sweep.evaluate import block_of, chunk_points, evaluate_chunk
import numpy as np
import pytest
import yaml
import zarr

BASE = {'axes': {'friction.tau_minus': {'linspace': [1.0, 5.0, 5]},
                 'gait.amplitude': {'logspace': [-3, -1, 4]}},
        'outputs': ['displacement', 'speed', 'predicted']}
# exact results: rounding only (docs/testing.md, 'Exact means 1e-12')
EXACT = 1e-12


def write(tmp_path, document, name='spec.yaml') -> str:
    path = tmp_path / name
    path.write_text(document if isinstance(document, str)
                    else yaml.safe_dump(document, sort_keys=False))
    return str(path)


def sweep(argv, capsys):
    code = main(['sweep'] + argv)
    captured = capsys.readouterr()
    return code, captured.err


def refused(tmp_path, capsys, document, field, extra=()):
    out = tmp_path / 'result.zarr'
    code, err = sweep([write(tmp_path, document), '--out', str(out), '--workers', '0',
                       *extra], capsys)
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1, err
    assert lines[0].startswith('crawler sweep: error: ') and field in lines[0], lines[0]
    assert not out.exists()
    return lines[0]


def with_axes(**axes):
    return dict(BASE, axes=axes)


@pytest.mark.parametrize('document, field', [
    (with_axes(**{'friction.tau_mnus': [1.0]}), 'friction.tau_mnus'),
    (with_axes(**{'gait.amplitude': []}), 'axes.gait.amplitude: empty axis'),
    (with_axes(**{'gait.amplitude': {'linspace': [0.1, 0.2, 0]}}), 'axes.gait.amplitude'),
    (with_axes(**{'friction.tau_minus': {'linspace': [-1.0, 1.0, 3]}}),
     'friction.tau_minus must be >= 0.0'),
    (with_axes(**{'gait.segment_fraction': [0.5, 1.0]}), 'gait.segment_fraction must be < 1'),
    (with_axes(**{'emulator.rate': [10.0]}), 'axes.emulator.rate: not a sweep parameter'),
    (with_axes(**{'gait.cycles': [1, 2]}), 'axes.gait.cycles: not a sweep parameter'),
    (with_axes(**{'body.segments': {'linspace': [1, 10, 10]}}), 'axes.body.segments'),
    (with_axes(**{'body.segments': [2.5]}), 'body.segments must be of type int'),
    (with_axes(**{'gait.type': ['breathing', 'crawl']}), 'gait.type must be one of'),
    (with_axes(**{'gait.amplitude': [0.1, 0.1]}), 'a value is given twice'),
    (with_axes(**{'gait.amplitude': {'linspace': [-0.1, 0.1, 3]}}),
     'gait.amplitude = 0.0'),       # delta = 0 is no stroke
    (with_axes(**{'gait.amplitude': [-0.5, -1.5]}), 'gait.amplitude = -1.5'),  # L + delta
    (dict(with_axes(**{'friction.tau_minus': [0.0, 1.0]}), set={'friction.tau_plus': 0.0}),
     'can all be 0 at once'),
    (with_axes(**{'friction.mu_plus': {'sobol': [0.0, 1.0]}}), 'samples'),
    (dict(with_axes(**{'friction.mu_plus': {'sobol': [0.0, 1.0]}}), samples=100),
     'samples: expected a power of two'),
    (with_axes(**{'friction.mu_plus': {'sobol': [1.0, 0.5]}}), 'low < high'),
    (with_axes(law={'friction.tau_minus': [1.0, 0.0], 'friction.mu_minus': [0.0]}),
     'axes.law.friction.mu_minus: 1 values, the group has 2'),
    (with_axes(law={'friction.tau_minus': [1.0, 0.0], 'friction.tau_plus': [0.5, 0.0]}),
     'can all be 0 at once'),
    (dict(BASE, outputs=['displacement', 'efficency']), "unknown output 'efficency'"),
    (dict(BASE, outputs=[]), 'outputs'),
    (dict(BASE, chunk=0), 'chunk'),
    (dict(BASE, extra=1), "unknown key 'extra'"),
    (dict(BASE, set={'gait.type': 'square_wave', 'gait.wave_width': 2.0}),
     'gait.amplitude = '),     # the wave is wider than the body at every point
    (dict(BASE, params='missing.yaml'), 'missing.yaml'),
    ('axes: [1, 2', 'not valid YAML'),
])
def test_bad_spec_is_refused_with_one_line(tmp_path, capsys, document, field):
    refused(tmp_path, capsys, document, field)


def test_bad_flags_are_refused(tmp_path, capsys):
    refused(tmp_path, capsys, BASE, '--workers must be >= 0', ('--workers', '-1'))
    spec = write(tmp_path, BASE)
    code, err = sweep([spec], capsys)
    assert code == 2 and '--out' in err and len(err.strip().splitlines()) == 1
    code, err = sweep([spec, '--out', str(tmp_path / 'r.zarr'), '--z', 'speed'], capsys)
    assert code == 2 and '--z' in err and not (tmp_path / 'r.zarr').exists()


def test_a_store_of_another_spec_is_refused_and_left_alone(tmp_path, capsys):
    out = tmp_path / 'result.zarr'
    assert sweep([write(tmp_path, BASE), '--out', str(out), '--workers', '0'], capsys)[0] == 0
    before = {p: os.stat(p).st_mtime_ns for p in out.rglob('*')}
    other = with_axes(**{'friction.tau_minus': {'linspace': [1.0, 5.0, 6]},
                         'gait.amplitude': {'logspace': [-3, -1, 4]}})
    code, err = sweep([write(tmp_path, other, 'other.yaml'), '--out', str(out), '--workers',
                       '0'], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert 'spec differs at axes.friction.tau_minus' in err
    assert {p: os.stat(p).st_mtime_ns for p in out.rglob('*')} == before
    # a directory that is no sweep store is refused too, and left as it was
    plain = tmp_path / 'plain'
    plain.mkdir()
    code, err = sweep([write(tmp_path, BASE), '--out', str(plain), '--workers', '0'], capsys)
    assert code == 2 and 'not a' in err and list(plain.iterdir()) == []


def test_the_store_holds_the_core_values(tmp_path, capsys):
    out = tmp_path / 'result.zarr'
    document = dict(BASE, outputs=['displacement', 'speed', 'predicted', 'difference',
                                   'regime', 'sign'])
    assert sweep([write(tmp_path, document), '--out', str(out), '--workers', '0'],
                 capsys)[0] == 0
    root = zarr.open_group(str(out), mode='r')
    taus, deltas = root['friction.tau_minus'][:], root['gait.amplitude'][:]
    np.testing.assert_array_equal(taus, np.linspace(1.0, 5.0, 5))
    np.testing.assert_array_equal(deltas, np.logspace(-3, -1, 4))
    assert tuple(root['displacement'].metadata.dimension_names) == ('friction.tau_minus',
                                                                    'gait.amplitude')
    for i, tau in enumerate(taus):
        for j, delta in enumerate(deltas):
            params = schema.resolve({'friction.tau_minus': float(tau),
                                     'gait.amplitude': float(delta)})
            stroke, law = schema.build_stroke(params), schema.build_friction(params)
            schedule = Schedule.of(stroke, params['gait.rate'])
            expected = cycle_displacements(schedule, law, 1)[0]
            assert root['displacement'][i, j] == expected
            # and the paper's: a dry breather moves (3.15) a cycle, to 1e-12 relative (at
            # tau_- = tau_+ it stands still: 0 to 1e-12 of its stroke)
            alpha = tau / (tau + params['friction.tau_plus'])
            still = EXACT * abs(delta) if alpha == 0.5 else 0.0
            assert expected == pytest.approx(eq_3_15(delta, alpha), rel=EXACT, abs=still)
            assert root['speed'][i, j] == expected / stroke.period
            closed = predict(stroke, law)
            assert root['predicted'][i, j] == closed.displacement
            assert root['difference'][i, j] == expected - closed.displacement
            assert root['regime'][i, j] == 2 and root['admissible'][i, j] == 1  # sliding
            assert root['sign'][i, j] == np.sign(expected)
    attributes = root.attrs
    assert json.loads(attributes['spec']) == specs.load(str(tmp_path / 'spec.yaml')).canonical()
    assert attributes['crawler_ros_version'] == '0.1.0'
    assert 'tau_minus - mu_minus v for v < 0' in attributes['convention']
    assert root['chunk_record'][:].tolist()[0][:2] == [1.0, 1.0]   # written once, by run 1
    assert list(root['field'][:]) == ['writes', 'run', 'time', 'seconds']
    # a rerun finds every chunk stored and computes none
    code, err = sweep([str(tmp_path / 'spec.yaml'), '--out', str(out), '--workers', '0'],
                      capsys)
    assert code == 0 and '1 of 1 chunks stored already (resumed); computing 0' in err
    assert zarr.open_group(str(out), mode='r')['chunk_record'][0, 0] == 1.0


def test_metrics_outputs_are_those_of_core_metrics(tmp_path, capsys):
    out = tmp_path / 'result.zarr'
    names = ['displacement', 'speed', 'period', 'dissipation', 'efficiency', 'travel',
             'stick_fraction', 'peak_force']
    document = {'set': {'gait.type': 'square_wave', 'body.segments': 8, 'gait.rate': 20.0,
                        'friction.tau_plus': 0.0, 'friction.mu_minus': 1.0,
                        'friction.mu_plus': 2.0},
                'axes': {'gait.wave_epsilon': [-0.5, 0.3], 'friction.tau_minus': [0.5, 1.0],
                         'body.segments': [4, 8]},
                'outputs': names}
    assert sweep([write(tmp_path, document), '--out', str(out), '--workers', '0'],
                 capsys)[0] == 0
    root = zarr.open_group(str(out), mode='r')
    for i, eps in enumerate((-0.5, 0.3)):
        for j, tau in enumerate((0.5, 1.0)):
            for k, segments in enumerate((4, 8)):
                params = schema.resolve({**document['set'], 'gait.wave_epsilon': eps,
                                         'friction.tau_minus': tau, 'body.segments': segments})
                figures = metrics.evaluate([schema.build_stroke(params)],
                                           schema.build_friction(params), 20.0)
                for name in names:
                    assert root[name][i, j, k] == getattr(figures, name)[0], name
    assert 0.0 < root['stick_fraction'][:].max() <= 1.0 and root['dissipation'][:].min() > 0.0


def test_chunks_tile_the_grid_once():
    for shape, target in (((50, 40), 2000), ((1000, 1000), 10000), ((7, 13, 5), 30),
                          ((3,), 1), ((4, 4), 100)):
        block = grid.chunk_shape(shape, target)
        assert np.prod(block) <= max(1, target)
        seen = np.zeros(shape, dtype=int)
        for k in range(grid.count(shape, block)):
            seen[grid.slices(shape, block, k)] += 1
        assert (seen == 1).all(), (shape, target)
    assert grid.chunk_shape((1000, 1000), 10000) == (10, 1000)


def test_zipped_laws_and_sobol_samples(tmp_path):
    laws = [Friction(1.0, 0.4), Friction(0.0, 0.0, 4.0, 1.0), Friction(1.0, 0.5, 2.0, 4.0)]
    document = {'axes': {'law': {name: [float(getattr(f, name.split('.')[1])) for f in laws]
                                 for name in specs.FRICTION},
                         'gait.amplitude': {'sobol': [0.05, 0.3]},
                         'gait.period': {'sobol': [0.5, 2.0]}},
                'samples': 8, 'seed': 3, 'set': {'gait.rate': 20.0}, 'chunk': 5}
    spec = specs.parse(document)
    assert spec.dims == ('law', 'sample') and spec.shape == (3, 8)
    again = specs.parse(document)
    np.testing.assert_array_equal(spec.axes[-1].values, again.axes[-1].values)
    assert spec.axes[-1].values.min() >= 0.5 and spec.axes[-1].values.max() <= 2.0
    for k in range(grid.count(spec.shape, block_of(spec))):
        points, region = chunk_points(spec, k)
        result = evaluate_chunk(spec, k)['outputs']['displacement'].ravel()
        laws_at = np.repeat(np.arange(3)[region[0]], region[1].stop - region[1].start)
        samples = np.tile(np.arange(8)[region[1]], region[0].stop - region[0].start)
        for value, law, sample, stroke in zip(result, laws_at, samples,
                                              (points.strokes[o] for o in points.owner)):
            assert stroke.delta == spec.axes[-2].values[sample]
            assert stroke.period == spec.axes[-1].values[sample]
            schedule = Schedule.of(stroke, 20.0)
            assert value == cycle_displacements(schedule, laws[law], 1)[0]


def test_plot_draws_a_map(tmp_path, capsys):
    out = tmp_path / 'result.zarr'
    document = dict(BASE, outputs=['displacement', 'regime', 'predicted'])
    assert sweep([write(tmp_path, document), '--out', str(out), '--workers', '0'],
                 capsys)[0] == 0
    for z in ('displacement', 'regime'):
        png = tmp_path / f'{z}.png'
        code, err = sweep(['plot', str(out), '--x', 'friction.tau_minus', '--y',
                           'gait.amplitude', '--z', z, '--out', str(png)], capsys)
        assert code == 0, err
        assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' and png.stat().st_size > 10000
    for argv, field in ((['--x', 'friction.tau_plus', '--y', 'gait.amplitude', '--z',
                          'speed'], '--x'),
                        (['--x', 'friction.tau_minus', '--y', 'gait.amplitude', '--z',
                          'speed'], '--z')):
        code, err = sweep(['plot', str(out), *argv, '--out', str(tmp_path / 'bad.png')],
                          capsys)
        assert code == 2 and field in err and len(err.strip().splitlines()) == 1
        assert not (tmp_path / 'bad.png').exists()


def test_a_set_stop_ends_the_sweep_after_the_chunk_being_stored(tmp_path):
    # the signal handler's Event: its KeyboardInterrupt may be lost in a weakref callback
    import threading
    from crawler_ros.sweep.engine import InProcess, sweep as run_chunks
    from crawler_ros.sweep.store import open_store
    spec = specs.parse({'axes': {'friction.tau_minus': {'linspace': [1.0, 2.0, 6]}},
                        'chunk': 2})
    store = open_store(str(tmp_path / 'out.zarr'), spec)
    stop = threading.Event()
    stop.set()
    with open(os.devnull, 'w') as quiet, InProcess() as engine:
        with pytest.raises(KeyboardInterrupt):
            run_chunks(spec, store, engine, quiet, stop)
    assert (store.chunks, len(store.missing())) == (3, 2)


def test_a_cluster_that_gives_up_is_one_line_and_keeps_what_is_stored(tmp_path, capsys,
                                                                      monkeypatch):
    # distributed raises KilledWorker for a chunk that killed allowed-failures workers
    from types import SimpleNamespace
    from distributed import KilledWorker
    from crawler_ros.sweep import run
    from crawler_ros.sweep.engine import InProcess

    class GivesUp(InProcess):

        def results(self, function, shared, tasks):
            tasks = iter(tasks)
            yield function(shared, next(tasks))
            raise KilledWorker('evaluate_chunk-1', SimpleNamespace(address='tcp://127.0.0.1:1'), 3)

    monkeypatch.setattr(run, '_engine', lambda scheduler, workers: GivesUp())
    spec = write(tmp_path, {'axes': {'friction.tau_minus': {'linspace': [1.0, 2.0, 6]}},
                            'chunk': 2})
    out = str(tmp_path / 'out.zarr')
    code, err = sweep([spec, '--out', out], capsys)
    failed = [line for line in err.splitlines() if 'the cluster failed' in line]
    assert code == 1 and 'Traceback' not in err, err
    assert len(failed) == 1 and 'KilledWorker' in failed[0], err
    assert '1 of 3 chunks stored' in failed[0], err
    # the rerun computes the two chunks left, not the stored one
    monkeypatch.undo()
    code, err = sweep([spec, '--out', out, '--workers', '0'], capsys)
    assert code == 0 and '1 of 3 chunks stored already (resumed); computing 2' in err, err
