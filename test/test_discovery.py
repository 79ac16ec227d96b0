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
Discovery on loopback: every participant finds every other within a bound.

Six rclpy processes start 0.3 s apart in the test run's domain (scripts/discovery_check.py)
and report when each matched each other's writer. Without config/fastdds.xml the pairs
whose earlier participant was past its first 0.5 s matched only at that one's periodic
announcement, 3 s on (docs/reliability.md, Discovery); with it every pair is matched
within about 0.5 s.
"""

import json
import os
import subprocess
import sys

from crawler_ros import harness

SCRIPT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                      'scripts', 'discovery_check.py')
BOUND = 2.0  # [s] from the later of two starts to their match; 3 s without the profile


def test_six_participants_discover_each_other_within_the_bound():
    env = harness.loopback_env()
    assert env['FASTRTPS_DEFAULT_PROFILES_FILE'].endswith('fastdds.xml')
    done = subprocess.run([sys.executable, SCRIPT, '--count', '6', '--wait', '4',
                           '--domain', env['ROS_DOMAIN_ID']],
                          env=env, capture_output=True, text=True, timeout=60)
    result = json.loads(done.stdout.splitlines()[-1])
    assert result['complete'], result
    assert result['slowest_match'] < BOUND, result
