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
The crawler's data over shared memory or over UDP loopback: fast mode and latency, side by side.

Each variant is a Fast DDS profile (FASTRTPS_DEFAULT_PROFILES_FILE) that every process of a
`crawler bench` run gets: `shm` is config/fastdds.xml without its defaultUnicastLocatorList
(the data goes over shared memory, as rmw_fastrtps sets it under
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST), `udp` is config/fastdds.xml itself (the data on
127.0.0.1). The variants alternate (shm, udp, shm, udp, ...) so that the machine's load
falls on both alike. Each round: one fast-mode run (20 cycles at 2000 setpoints/s, the
rate and what the bag kept) and one real-time latency run (10 s at 1 kHz: p50, p99, max).

    python scripts/transport_compare.py --rounds 3
"""

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
PROFILE = os.path.join(os.path.dirname(HERE), 'config', 'fastdds.xml')


def shm_profile(directory: str) -> str:
    """Write config/fastdds.xml without its defaultUnicastLocatorList; return its path."""
    with open(PROFILE) as stream:
        text = stream.read()
    stripped = re.sub(r'\s*<defaultUnicastLocatorList>.*?</defaultUnicastLocatorList>', '',
                      text, flags=re.S)
    if stripped == text:
        raise SystemExit(f'{PROFILE} has no defaultUnicastLocatorList to leave out')
    path = os.path.join(directory, 'shm.xml')
    with open(path, 'w') as stream:
        stream.write(stripped)
    return path


def measure() -> dict:
    """One round in this process (its profile from the environment)."""
    from crawler_ros import bench
    with tempfile.TemporaryDirectory(prefix='transport-') as work:
        fast = bench._fast_run(20, 2000.0, work, 0)
    latency = bench._latency_once(1000, 10.0)
    return {'fast_setpoints_per_s': round(fast['setpoints_per_s'], 1),
            'fast_lost_in_bag': fast['expected'] - fast['in_bag'],
            'latency_p50_ms': latency['p50_ms'], 'latency_p99_ms': latency['p99_ms'],
            'latency_max_ms': latency['max_ms'], 'latency_lost': latency['lost']}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--rounds', type=int, default=3)
    parser.add_argument('--measure', action='store_true', help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.measure:
        print(json.dumps(measure()), flush=True)
        return 0
    with tempfile.TemporaryDirectory(prefix='transport-') as directory:
        variants = {'shm': shm_profile(directory), 'udp': PROFILE}
        for round_ in range(args.rounds):
            for name, path in variants.items():
                env = dict(os.environ, FASTRTPS_DEFAULT_PROFILES_FILE=path,
                           FASTDDS_DEFAULT_PROFILES_FILE=path)
                done = subprocess.run([sys.executable, __file__, '--measure'], env=env,
                                      capture_output=True, text=True, timeout=600)
                lines = done.stdout.strip().splitlines()
                result = json.loads(lines[-1]) if done.returncode == 0 and lines else {
                    'error': (done.stderr.strip().splitlines() or ['?'])[-1]}
                print(json.dumps(dict(result, variant=name, round=round_)), flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
