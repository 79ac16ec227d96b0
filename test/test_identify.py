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

"""Substrate identification (core only): coverage of the 95 % intervals, identifiability."""

from crawler_ros.core import params as schema
from crawler_ros.core.friction import Friction
from crawler_ros.core.identify import fit, normalised, Predictor, stroke_key
import numpy as np
import pytest

CASES = {
    'dry': (Friction(3.0, 1.0), [{'gait.amplitude': 0.1}]),
    'newtonian': (Friction(0.0, 0.0, 4.0, 1.0), [{'gait.amplitude': 0.1}]),
    'bingham': (Friction(1.5, 0.5, 1.0, 0.2),
                [{'gait.period': p, 'gait.amplitude': a}
                 for p, a in ((0.1, 0.1), (0.4, 0.1), (1.6, 0.1), (0.4, 0.2))]),
}
RUNS, CYCLES, SIGMA = 50, 3, 2e-4


def noisy_run(law, strokes, seed, predictor):
    """Cycles of known strokes: exact displacement + Gaussian noise, u within +-30 %."""
    rng = np.random.default_rng(seed)
    cycles = []
    for stroke in strokes:
        params = dict(schema.DEFAULTS, **stroke)
        predictor.stroke(params)
        exact = predictor.displacements([stroke_key(params)], law)[0]
        cycles += [{'params': params, 'measured': exact + rng.normal(0.0, SIGMA),
                    'uncertainty': SIGMA * rng.uniform(0.7, 1.3)} for _ in range(CYCLES)]
    return cycles


@pytest.mark.parametrize('model', sorted(CASES))
def test_the_95_percent_intervals_cover_the_true_law_in_90_percent_of_runs(model):
    law, strokes = CASES[model]
    truth, predictor = normalised(law), Predictor()
    inside = {}
    for seed in range(RUNS):
        result = fit(noisy_run(law, strokes, seed, predictor), model, predictor,
                     design=False)
        for name, entry in result.law.items():
            inside[name] = inside.get(name, 0) + (entry['low'] <= truth[name] <= entry['high'])
    print(model, {k: v / RUNS for k, v in inside.items()})
    assert set(inside) == {k for k, v in truth.items() if v > 0.0 or model == 'bingham'}
    assert all(count >= 0.9 * RUNS for count in inside.values()), inside


@pytest.mark.parametrize('model', sorted(CASES))
def test_exact_cycles_give_the_law_exactly(model):
    # docs/real-robot.md: cycles without noise (the closed form, or the core where there is
    # none) are fitted to the normalised law to 1e-12 relative (measured 5e-15); a fit off
    # by 1e-11 fails here, where the noisy runs above cannot tell
    law, strokes = CASES[model]
    predictor, cycles = Predictor(), []
    for stroke in strokes:
        params = dict(schema.DEFAULTS, **stroke)
        predictor.stroke(params)
        exact = predictor.displacements([stroke_key(params)], law)[0]
        cycles += [{'params': params, 'measured': exact, 'uncertainty': SIGMA}] * CYCLES
    result = fit(cycles, model, predictor, design=False)
    truth = normalised(law)
    assert set(result.law) == {k for k, v in truth.items() if v > 0.0 or model == 'bingham'}
    for name, entry in result.law.items():
        assert entry['value'] == pytest.approx(truth[name], rel=1e-12, abs=0.0), name
        assert entry['low'] <= truth[name] <= entry['high'], name
    assert result.residual_rms <= 1e-12 * max(abs(c['measured']) for c in cycles)


def test_the_fit_recovers_the_ratio_not_the_scale():
    law, strokes = CASES['dry']
    predictor = Predictor()
    cycles = noisy_run(law.scaled(7.0), strokes, 1, predictor)
    result = fit(cycles, 'dry', predictor)
    # noise 2e-4 m on 0.05 m cycles, 3 of them: alpha within 0.01 (5 sd of the fit)
    assert result.law['tau_minus']['value'] == pytest.approx(0.75, abs=0.01)
    assert result.law['tau_minus']['value'] + result.law['tau_plus']['value'] == 1.0
    assert result.next_experiment['coefficient'] == 'tau_minus'
    # the larger stroke carries more information on alpha (3.15): without limits, the
    # largest candidate (4 x the amplitude seen, in floats)
    assert result.next_experiment['gait.amplitude'] == pytest.approx(0.4, rel=1e-12, abs=0.0)
    assert result.next_experiment['sd_after'] < result.next_experiment['sd_now']


def test_bingham_needs_more_than_one_rate():
    law = CASES['bingham'][0]
    predictor = Predictor()
    cycles = noisy_run(law, [{'gait.amplitude': 0.1}, {'gait.amplitude': 0.2}], 0, predictor)
    with pytest.raises(ValueError, match='more than one rate'):
        fit(cycles, 'bingham', predictor)


def test_identification_recovers_an_emulated_robots_law_from_its_odometry():
    """The emulator's sensor model (87 Hz +-30 %, noise, drops) through the estimator's tracker."""
    from crawler_ros.core.contract import GaitDescription
    from crawler_ros.core.estimation import CycleTracker
    from crawler_ros.core.schedule import Schedule
    from crawler_ros.core.sensor import measured_run, SensorModel
    law = Friction(2.0, 1.0)  # alpha = 2/3
    cycles = []
    for seed, amplitude in enumerate((0.1, 0.2)):
        params = dict(schema.DEFAULTS, **{'gait.amplitude': amplitude, 'gait.rate': 100.0})
        schedule = Schedule.of(schema.build_stroke(params), params['gait.rate'])
        tracker = CycleTracker()
        tracker.set_gait(GaitDescription.from_dict({
            'params': params, 'start_ns': 0, 'first_cycle': 0, 'epoch': 0,
            'schedule': schedule.describe()}), law)
        stamps, x = measured_run(schedule, law, 4, SensorModel(), seed)
        for stamp, value in zip(stamps, x):
            for result in tracker.add(int(stamp), float(value), law):
                cycles.append({'params': params, 'measured': result.measured,
                               'uncertainty': result.uncertainty})
    assert len(cycles) == 8
    result = fit(cycles, 'dry')
    entry = result.law['tau_minus']
    assert entry['low'] <= 2.0 / 3.0 <= entry['high'] and entry['high'] - entry['low'] < 0.02
    assert result.residual_rms < 5e-4
