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

"""`crawler run` checks its bag: a recorder made to drop samples makes it fail (exit 3)."""

import os
import subprocess

from ament_index_python.packages import get_package_prefix

CRAWLER = os.path.join(get_package_prefix('crawler_ros'), 'lib', 'crawler_ros', 'crawler')


def test_a_bag_short_of_setpoints_fails_the_run(tmp_path):
    bag = tmp_path / 'bag'
    scratch = tmp_path / 'tmp'
    scratch.mkdir()
    # fault injection is for tests: it needs CRAWLER_FAULTS=1 beside the hook
    env = dict(os.environ, CRAWLER_RECORDER_DROP='/crawler/odom:100:25', CRAWLER_FAULTS='1',
               TMPDIR=str(scratch))
    result = subprocess.run([CRAWLER, 'run', '--fast', '--cycles', '2', '--set',
                             'gait.rate=100.0', '--bag', str(bag), '--json'],
                            capture_output=True, text=True, timeout=120, env=env)
    assert result.returncode == 3, result.stderr
    lines = [x for x in result.stderr.splitlines() if 'bag incomplete' in x]
    # one line per short stream; samples 100..124 are stamps 1.00 .. 1.24 s at 100 Hz
    assert lines == ['crawler run: bag incomplete: /crawler/odom: 176 of 201, 25 missing; '
                     'first gap: 25 from 1.000000000 s to 1.240000000 s '
                     '(stamps 1000000000..1240000000 ns)'], result.stderr
    # the nodes' logs are kept for a run that failed, and named
    kept = [p.name for p in scratch.iterdir() if p.name.startswith('crawler-run-')]
    assert len(kept) == 1 and f'logs are in {scratch / kept[0]}' in result.stderr
    info = subprocess.run([CRAWLER, 'bag', 'info', str(bag), '--json'], capture_output=True,
                          text=True, timeout=60)
    assert '"complete": false' in info.stdout and '"missing": 25' in info.stdout


def test_a_recorder_deaf_for_good_fails_the_run(tmp_path):
    # deaf from 1 s after its start and never healed: its ERROR comes within 14.5 s of the
    # last thing it heard (nodes/hearing.py), inside the 20 s run; crawler run exits 1
    scratch = tmp_path / 'tmp'
    scratch.mkdir()
    env = dict(os.environ, CRAWLER_RECORDER_DEAF='1:0', CRAWLER_FAULTS='1',
               TMPDIR=str(scratch))
    result = subprocess.run([CRAWLER, 'run', '--cycles', '2', '--set', 'gait.period=10.0',
                             '--bag', str(tmp_path / 'bag')],
                            capture_output=True, text=True, timeout=120, env=env)
    assert result.returncode == 1, result.stdout + result.stderr
    errors = [x for x in result.stderr.splitlines() if 'error' in x]
    assert any('the recorder said:' in x and 'readers recreated 2 times without effect' in x
               for x in errors), result.stderr
