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

"""Let the tests see the installed crawler_ros, never the source tree."""

import fcntl
import os
import sys
import tempfile

# `python -m pytest` from the repo root puts the root first on sys.path, where the source
# package would shadow the colcon install that the tests are meant to exercise.
_SOURCE_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != _SOURCE_ROOT]

# One DDS domain per test run, kept on loopback, so parallel runs never cross-talk. Shells
# from env.sh take domains 1..101; test runs take one of 102..231, claimed with a lock file
# held for the whole run, so two runs on this machine never share one.
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'


def _claim_domain():
    for step in range(130):
        domain = 102 + (os.getpid() + step) % 130
        lock = open(os.path.join(tempfile.gettempdir(), f'crawler_ros-domain-{domain}.lock'),
                    'w')
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            lock.close()
            continue
        return domain, lock
    raise RuntimeError('no free ROS domain in 102..231 for this test run')


_DOMAIN, _DOMAIN_LOCK = _claim_domain()
os.environ['ROS_DOMAIN_ID'] = str(_DOMAIN)
