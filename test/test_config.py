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


@pytest.mark.parametrize('preset', PRESETS)
def test_each_preset_moves_as_the_paper_says(preset):
    params = schema.resolve(schema.load_file(os.path.join(SHARE, 'config', preset)))
    stroke, friction = schema.build_stroke(params), schema.build_friction(params)
    measured = cycle_displacements(Schedule.of(stroke, params['gait.rate']), friction, 1)[0]
    paper = predict(stroke, friction)
    if paper.displacement is None:
        assert paper.regime == 'none'
        return
    assert paper.admissible
    assert measured == pytest.approx(paper.displacement, rel=params['estimator.tolerance'])
