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

"""`crawler run --robot-odom` starts on a matched publisher: silent at rest, or refused."""

import json
import os
import subprocess
import time

from ament_index_python.packages import get_package_prefix
from crawler_ros.bag import read_raw
from crawler_ros.bag.completeness import cdr_string, header_stamp_ns
from crawler_ros.robot import UNJUDGED_FIRST
from processes import run_against_emulator

LIB = os.path.join(get_package_prefix('crawler_ros'), 'lib', 'crawler_ros')
CRAWLER = os.path.join(LIB, 'crawler')
CYCLES = 3


def test_a_robot_silent_at_rest_is_judged_from_its_first_bracketed_boundary(tmp_path):
    # the emulated robot sends no odometry before the first command reaches it
    run = run_against_emulator(
        {'silent_at_rest': 'true', 'seed': 4},
        ['--cycles', str(CYCLES), '--set', 'gait.period=0.5', '--timeout', '40',
         '--bag', str(tmp_path / 'bag')])
    out, err = run.stdout, run.stderr
    assert run.returncode == 0, out + err
    document = json.loads(out)
    judged = [c['cycle'] for c in document['cycles']]
    # all but the first, at least: the first may have no sample before its boundary
    assert set(range(2, CYCLES + 1)) <= set(judged), (judged, err)
    assert sorted(judged + document['unjudged']) == list(range(1, CYCLES + 1)), document
    assert all(abs(c['displacement'] - 0.05) < 1e-3 for c in document['cycles']), document
    assert document['notes'] == [UNJUDGED_FIRST]
    # and the robot was silent until then: its first odometry comes after the gait began
    bag = tmp_path / 'bag'
    gait = json.loads(cdr_string(next(d for _, _, _, d in read_raw(bag, ['/crawler/gait']))))
    first = min(header_stamp_ns(d) for _, _, _, d in read_raw(bag, ['/robot/odom']))
    assert first >= gait['start_ns'], (first, gait['start_ns'])


def test_a_topic_without_a_publisher_is_refused_in_one_line(tmp_path):
    started = time.monotonic()
    result = subprocess.run(
        [CRAWLER, 'run', '--robot-odom', '/nobody/odom', '--cycles', '1', '--timeout', '8',
         '--no-bag'], capture_output=True, text=True, timeout=60,
        env=dict(os.environ, TMPDIR=str(tmp_path)))
    took = time.monotonic() - started
    assert result.returncode == 1, result.stderr
    errors = [line for line in result.stderr.splitlines() if 'error' in line]
    assert len(errors) == 1, result.stderr
    assert 'no publisher of /nobody/odom matched the estimator in' in errors[0]
    # refused once --timeout bounds the wait, not at the 30 s default
    assert took < 30.0, took
