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
The whole system as separate processes, started from the ament index executables.

Each stroke family runs through `crawler run` in fast mode and in real time; the
per-cycle displacements must equal `crawler simulate`'s (docs/interfaces.md: to 1e-12
relative; here they are the same floating-point numbers).
"""

import json
import os
import subprocess

from ament_index_python.packages import get_package_prefix
import pytest

CRAWLER = os.path.join(get_package_prefix('crawler_ros'), 'lib', 'crawler_ros', 'crawler')

FAMILIES = {
    'breathing_dry': ['gait.type=breathing'],
    'breathing_bingham': ['gait.type=breathing', 'body.segments=3', 'friction.mu_minus=2.0',
                          'friction.mu_plus=0.5', 'gait.amplitude=-0.2'],
    'constant_length': ['gait.type=constant_length', 'body.segments=2',
                        'friction.tau_plus=0.0', 'friction.mu_plus=1.0'],
    'composite_stride': ['gait.type=composite_stride', 'body.segments=2'],
    'square_wave_stick_slip': ['gait.type=square_wave', 'body.segments=8',
                               'gait.wave_width=0.125', 'gait.wave_speed=2.0'],
    'square_wave_sliding': ['gait.type=square_wave', 'body.segments=8', 'gait.wave_speed=2.0',
                            'friction.tau_minus=0.0', 'friction.tau_plus=0.0',
                            'friction.mu_minus=4.0', 'friction.mu_plus=1.0'],
    'peristaltic_wave': ['gait.type=peristaltic_wave', 'body.segments=6',
                         'gait.wave_width=0.5', 'gait.wave_speed=1.0',
                         'friction.mu_minus=1.0'],
}


def crawler(*args, timeout=120):
    result = subprocess.run([CRAWLER, *args], capture_output=True, text=True, timeout=timeout)
    assert result.returncode == 0, result.stdout + result.stderr
    return json.loads(result.stdout)


def sets(family):
    return [arg for item in FAMILIES[family] for arg in ('--set', item)] + [
        '--set', 'gait.rate=40.0']


@pytest.fixture(scope='module')
def simulated():
    return {family: crawler('simulate', '--cycles', '2', '--json', *sets(family))
            for family in FAMILIES}


@pytest.mark.parametrize('family', sorted(FAMILIES))
def test_fast_mode_matches_simulate(family, simulated, tmp_path):
    run = crawler('run', '--cycles', '2', '--fast', '--json', '--bag', str(tmp_path / 'bag'),
                  *sets(family))
    expected = [c['displacement'] for c in simulated[family]['cycles']]
    assert [c['displacement'] for c in run['cycles']] == expected


@pytest.mark.parametrize('family', sorted(FAMILIES))
def test_real_time_matches_simulate(family, simulated, tmp_path):
    run = crawler('run', '--cycles', '2', '--json', '--bag', str(tmp_path / 'bag'),
                  *sets(family))
    expected = [c['displacement'] for c in simulated[family]['cycles']]
    assert [c['displacement'] for c in run['cycles']] == expected
    assert run['prediction'] == simulated[family]['prediction']


def test_run_reports_a_bad_parameter_in_one_line(tmp_path):
    result = subprocess.run([CRAWLER, 'run', '--set', 'gait.wave_width=2.0', '--set',
                             'gait.type=square_wave'], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 2
    assert result.stderr.count('\n') == 1 and 'delta must be < L' in result.stderr
