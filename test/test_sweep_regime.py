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
The sweep's simulated regime of square waves against Table 2's classification by x1.

The reference is computed here, not by the code under test: x1 at every setpoint of the
cycle (schedule.sampled_run, the simulator's accumulation) and the classification of
`crawler paper`'s Table 2 as it was written there before it moved into the evaluator (the
velocity of the undeformed and deformed parts per sample interval, (4.3)).
"""

from crawler_ros.cli import main
from crawler_ros.core import params as schema
from crawler_ros.core.friction import Friction
from crawler_ros.core.schedule import sampled_run
from crawler_ros.sweep import outputs as registry
from crawler_ros.sweep import spec as specs
from crawler_ros.sweep.evaluate import evaluate_chunk
import numpy as np
import yaml
import zarr

# dry, Bingham both ways, Newtonian, a law with tau_+ = mu_- = 0, dry and viscous
LAWS = [Friction(1.0, 0.5), Friction(0.5, 0.0, 1.0, 2.0), Friction(0.0, 0.8, 2.0, 1.0),
        Friction(0.0, 0.0, 4.0, 1.0), Friction(1.0, 0.0, 0.0, 1.0),
        Friction(1.0, 0.5, 0.5, 0.5)]
EPSILONS = [-0.8, -0.45, -0.15, 0.15, 0.45, 0.8]
WIDTHS = [0.1, 0.3, 0.5, 0.7, 0.9]
SPEEDS = [1.0, 2.0]
FIXED = {'gait.type': 'square_wave', 'body.segments': 24, 'gait.rate': 10.0}
REGIMES = ('none', 'stick-slip', 'sliding')     # the stored codes 0, 1, 2
REST, SHARE = 1e-6, 1e-3


def reference(times, x, eps: float, delta: float, c: float):
    """Table 2's classification of a cycle from x1 at every setpoint (times [s], x [m])."""
    dt = np.diff(times)
    velocity = np.diff(x) / dt
    middle = 0.5 * (times[:-1] + times[1:])
    nu = velocity + eps * c * (middle < delta / c)        # the undeformed part, (4.3)
    scale = abs(eps) * c
    period = times[-1] - times[0]
    rest_undeformed = dt[np.abs(nu) <= REST * scale].sum() / period
    rest_deformed = dt[np.abs(nu - eps * c) <= REST * scale].sum() / period
    if rest_undeformed >= 1.0 - SHARE:
        return 'stick-slip', rest_undeformed, rest_deformed
    if rest_undeformed + rest_deformed <= SHARE:
        return 'sliding', rest_undeformed, rest_deformed
    return 'none', rest_undeformed, rest_deformed


def run_sweep(tmp_path, document) -> zarr.Group:
    path = tmp_path / 'spec.yaml'
    path.write_text(yaml.safe_dump(document, sort_keys=False))
    out = tmp_path / 'result.zarr'
    assert main(['sweep', str(path), '--out', str(out), '--workers', '0']) == 0
    return zarr.open_group(str(out), mode='r')


def test_simulated_regime_is_table2s_classification(tmp_path):
    document = {
        'set': FIXED,
        'axes': {'gait.wave_speed': SPEEDS, 'gait.wave_epsilon': EPSILONS,
                 'gait.wave_width': WIDTHS,
                 'law': {name: [float(getattr(f, name.split('.')[1])) for f in LAWS]
                         for name in specs.FRICTION}},
        'outputs': ['displacement', 'simulated_regime', 'rest_undeformed', 'rest_deformed'],
        'chunk': 100}
    root = run_sweep(tmp_path, document)
    assert set(root.attrs['outputs']) == set(document['outputs']) | {'classified'}
    stored = {name: root[name][:] for name in root.attrs['outputs']}
    seen, worst = set(), 0.0
    for a, c in enumerate(SPEEDS):
        for i, eps in enumerate(EPSILONS):
            for j, delta in enumerate(WIDTHS):
                for k, law in enumerate(LAWS):
                    params = schema.resolve({**FIXED, 'gait.wave_speed': c,
                                             'gait.wave_epsilon': eps,
                                             'gait.wave_width': delta})
                    times, _, x = sampled_run(schema.build_stroke(params), law, 10.0, 1)
                    regime, rest_u, rest_d = reference(times, x, eps, delta, c)
                    at = (a, i, j, k)
                    assert stored['displacement'][at] == x[-1]      # to the bit
                    assert REGIMES[stored['simulated_regime'][at]] == regime, (at, law)
                    assert stored['classified'][at] == 1
                    for name, want in (('rest_undeformed', rest_u), ('rest_deformed', rest_d)):
                        got = stored[name][at]
                        assert abs(got - want) <= 1e-12 * max(want, 1e-300), (name, at)
                        worst = max(worst, abs(got - want))
                    seen.add(regime)
    assert seen == set(REGIMES)
    assert worst <= 1e-15       # whole-ns sums against the float sums of the reference


def test_other_strokes_hold_the_fill_and_the_mask(tmp_path):
    document = {'set': {'body.segments': 6, 'gait.rate': 20.0},
                'axes': {'gait.type': ['breathing', 'square_wave', 'peristaltic_wave'],
                         'friction.tau_minus': [0.5, 1.0]},
                'outputs': ['displacement', 'simulated_regime', 'rest_deformed']}
    root = run_sweep(tmp_path, document)
    np.testing.assert_array_equal(root['classified'][:], [[0, 0], [1, 1], [0, 0]])
    regimes = root['simulated_regime'][:]
    assert (regimes[[0, 2]] == -1).all() and set(regimes[1].tolist()) <= {0, 1, 2}
    rest = root['rest_deformed'][:]
    assert (rest[[0, 2]] == 0.0).all() and not np.isnan(rest).any()
    assert root['rest_deformed'].metadata.fill_value != 0.0     # NaN: chunk not written


def test_classifying_leaves_the_displacement_bits_alone():
    document = {'set': dict(FIXED, **{'gait.wave_width': 0.3}),
                'axes': {'gait.wave_epsilon': [-0.6, 0.4],
                         'friction.tau_plus': [0.0, 0.5],
                         'friction.mu_minus': [0.0, 1.0, 3.0]},
                'outputs': ['displacement']}
    alone = specs.parse(document)
    both = specs.parse(dict(document, outputs=['displacement', 'simulated_regime']))
    plain = evaluate_chunk(alone, 0)['outputs']['displacement']
    classified = evaluate_chunk(both, 0)['outputs']
    assert plain.tobytes() == classified['displacement'].tobytes()
    assert set(classified) == {'displacement', 'simulated_regime', 'classified'}
    assert registry.stored(['rest_undeformed']) == ('rest_undeformed', 'classified')
