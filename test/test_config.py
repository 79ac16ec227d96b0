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

"""The embedded default and the paper presets, as installed (the launch file: test_launch)."""

import os

from ament_index_python.packages import get_package_share_directory
from crawler_ros.core import params as schema
from crawler_ros.core.schedule import cycle_displacements, Schedule
from crawler_ros.core.theory import predict
from oracles import assert_mirrored, table1_over_schedule
import pytest

SHARE = get_package_share_directory('crawler_ros')
PRESETS = sorted(f for f in os.listdir(os.path.join(SHARE, 'config'))
                 if f.endswith('.yaml') and f != 'crawler.yaml')


def test_the_default_config_is_the_schema():
    loaded = schema.load_file(os.path.join(SHARE, 'config', 'crawler.yaml'))
    design = ['body.length', 'body.segments', 'friction.tau_minus', 'friction.tau_plus',
              'friction.mu_minus', 'friction.mu_plus', 'gait.type', 'gait.period',
              'gait.amplitude', 'gait.stride_delta', 'gait.stride_lambda', 'gait.stride_h',
              'gait.wave_epsilon', 'gait.wave_width', 'gait.wave_speed', 'gait.cycles',
              'gait.rate', 'estimator.tolerance', 'recorder.output', 'recorder.storage']
    assert set(design) <= set(loaded)
    assert all(loaded[k] == schema.DEFAULTS[k] for k in loaded), loaded


def test_there_is_a_preset_per_paper_scenario():
    kinds = {schema.resolve(schema.load_file(os.path.join(SHARE, 'config', f)))['gait.type']
             for f in PRESETS}
    assert {'breathing', 'constant_length', 'composite_stride', 'square_wave'} <= kinds


# What each preset's cycle is checked against: 'exact' (the closed form of predict, which the
# core meets to 1e-12 relative: docs/interfaces.md), 'table1' (a Bingham breather: Table 1
# over the schedule, exactly; predict integrates the sin^2 stroke instead), 'continuum' (a
# sliding square wave: predict is the N -> infinity limit, met to first order in L/N),
# 'mirror' (no closed form: the mirrored body must move the mirrored way).
ORACLES = {'breathing_bingham.yaml': 'table1', 'breathing_dry.yaml': 'exact',
           'breathing_newtonian.yaml': 'exact', 'composite_stride_backward.yaml': 'exact',
           'composite_stride_forward.yaml': 'exact', 'constant_length.yaml': 'exact',
           'contraction_wave.yaml': 'exact', 'peristaltic_wave.yaml': 'mirror',
           'square_wave_sliding.yaml': 'continuum', 'square_wave_stick_slip.yaml': 'exact'}
EXACT = 1e-12


def test_every_preset_has_an_oracle():
    assert sorted(ORACLES) == PRESETS


@pytest.mark.parametrize('preset', PRESETS)
def test_each_preset_moves_as_the_paper_says(preset):
    params = schema.resolve(schema.load_file(os.path.join(SHARE, 'config', preset)))
    stroke, friction = schema.build_stroke(params), schema.build_friction(params)
    rate = params['gait.rate']
    measured = cycle_displacements(Schedule.of(stroke, rate), friction, 1)[0]
    paper = predict(stroke, friction)
    oracle = ORACLES[preset]
    if oracle == 'mirror':
        assert (paper.displacement, paper.regime) == (None, 'none')
        x = assert_mirrored(stroke, friction, rate, EXACT)
        assert x[-1] == measured
        return
    assert paper.admissible
    if oracle == 'exact':
        assert measured == pytest.approx(paper.displacement, rel=EXACT, abs=0.0)
    elif oracle == 'table1':
        assert paper.equation == 'Table 1 integrated'
        oracle = table1_over_schedule(stroke, friction, rate)
        assert measured == pytest.approx(oracle, rel=EXACT, abs=0.0)
        # the sampled stroke against the sin^2 one, O(step^2) (2.8e-6 at 200 setpoints/s):
        # the estimator, which judges it so, must not warn
        assert measured == pytest.approx(paper.displacement, abs=0.0,
                                         rel=params['estimator.tolerance'])
    else:
        assert (paper.regime, oracle) == ('sliding', 'continuum')
        # first order in L/N (test_theory.assert_converges): within 5 |eps| L/N
        bound = 5.0 * abs(stroke.epsilon) * stroke.length / stroke.n_segments
        assert abs(measured - paper.displacement) <= bound
