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

"""`crawler bench --quick --json`, the installed executable: it runs and has every key."""

import json
import os
import subprocess
import time

from ament_index_python.packages import get_package_prefix

CRAWLER = os.path.join(get_package_prefix('crawler_ros'), 'lib', 'crawler_ros', 'crawler')


def test_quick_bench_has_the_figures():
    start = time.monotonic()
    result = subprocess.run([CRAWLER, 'bench', '--quick', '--json'], capture_output=True,
                            text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert time.monotonic() - start < 60.0
    figures = json.loads(result.stdout)
    assert set(figures) == {'machine', 'quick', 'balance', 'cycles', 'batch', 'system',
                            'sweep', 'recorder', 'design', 'targets', 'speed_up'}
    assert figures['sweep'] == {'skipped': 'quick'}
    assert figures['design'] == {'skipped': 'quick'}
    assert figures['quick'] is True
    assert set(figures['machine']) == {'cpu', 'cores', 'python', 'numpy', 'system',
                                       'load_average', 'reference_ms'}
    assert len(figures['machine']['reference_ms']) == 2
    assert all(v > 0.0 for v in figures['machine']['reference_ms'])
    assert set(figures['balance']['us']) == {'1', '10', '100', '1000', '10000'}
    assert all(v > 0.0 for v in figures['balance']['us'].values())
    assert set(figures['cycles']) == {'breathing_1', 'constant_length', 'composite_stride',
                                      'square_wave_100', 'square_wave_1000'}
    for key, row in figures['cycles'].items():
        assert {'ms', 'batch_ms', 'intervals', 'displacement', 'predicted', 'rel_error',
                'equation', 'batch_vs_simulate'} <= set(row), key
        assert row['batch_vs_simulate'] <= 1e-12, key    # the same kernel: equal to rounding
    # the exact families are exact (docs/interfaces.md: 1e-12), the N = 1000 square wave
    # within 0.1 % of the continuum (first order in L/N: |eps| L/N = 5e-4 here)
    for key in ('breathing_1', 'constant_length', 'composite_stride'):
        assert figures['cycles'][key]['rel_error'] <= 1e-12, key
    assert figures['cycles']['square_wave_1000']['rel_error'] <= 1e-3
    assert set(figures['batch']['segment_steps_per_s']) == {'1', '100', '10000'}
    assert figures['system'] == {'skipped': 'quick'}
    assert set(figures['recorder']['writer']) == {'mcap', 'sqlite3'}
    for row in figures['recorder']['writer'].values():
        assert row['dropped'] == 0 and row['messages_per_s'] > 0
    assert figures['recorder']['node'] == {'skipped': 'quick'}
    assert set(figures['targets']) == {
        'balance_10_us', 'balance_10000_us', 'breathing_ms', 'breathing_error',
        'square_wave_1000_ms', 'square_wave_1000_error', 'batch_10000_segment_steps_per_s'}
    for row in figures['targets'].values():
        assert set(row) == {'value', 'target', 'sense', 'met'}
    assert set(figures['speed_up']) == {'numpy_figures', 'balance', 'cycles', 'batch'}
    assert set(figures['speed_up']['cycles']) == set(figures['cycles'])
    assert all(v > 0.0 for v in figures['speed_up']['balance'].values())
