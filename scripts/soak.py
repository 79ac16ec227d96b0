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

"""Soak: the whole system at 1 kHz for an hour (or --minutes M), memory sampled.

Starts the four nodes as `crawler run` does (crawler_ros.system's plan, through
crawler_ros.harness; this shell's ROS_DOMAIN_ID, loopback discovery), samples each
process's resident memory every --every seconds from /proc, and prints the growth per process at the end. Exit 1 if a
node died, a cycle was missed, or a process grew by more than --max-growth MiB after
the first sample (the warm-up: imports, DDS buffers, the first bag split). It also takes
the latency from each setpoint's stamp to DDS's receipt of its odometry here (as
`crawler bench` does) and fails if, after the first --latency-warm-up seconds, any is
above --max-latency-ms.
"""

import argparse
from array import array
import os
import sys
import tempfile
import time

from crawler_ros import harness, system
from crawler_ros.bag.completeness import header_stamp_ns
from crawler_ros.core import params as schema
from crawler_ros.core.schedule import Schedule
import numpy as np


def rss_mib(pid: int) -> float:
    with open(f'/proc/{pid}/status') as status:
        for line in status:
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) / 1024.0
    return float('nan')


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--minutes', type=float, default=60.0)
    parser.add_argument('--rate', type=float, default=1000.0, help='setpoints per second')
    parser.add_argument('--every', type=float, default=30.0, help='seconds between samples')
    parser.add_argument('--max-growth', type=float, default=20.0, help='MiB per process')
    parser.add_argument('--bag', default=None, help='bag directory (default: a temp dir)')
    parser.add_argument('--warm-up', type=float, default=120.0,
                        help='seconds before the reference sample (the estimator fills '
                        'its bounded odometry buffer in 100 s at 1 kHz)')
    parser.add_argument('--max-latency-ms', type=float, default=20.0,
                        help='bound on the stamp-to-odometry latency (issue 13: 20 ms)')
    parser.add_argument('--latency-warm-up', type=float, default=5.0,
                        help='seconds of odometry left out of the latency (start-up)')
    args = parser.parse_args(argv)
    params = schema.resolve({'gait.rate': args.rate, 'gait.cycles': 0})
    work = tempfile.mkdtemp(prefix='crawler-soak-')
    params['recorder.output'] = args.bag or os.path.join(work, 'bag')
    harness.params_file(params, os.path.join(work, 'params.yaml'))
    listener = harness.Listener('crawler_soak')
    rows = listener.watch_progress(system.DEFAULT_NAMESPACE)
    latencies = watch_latency(listener)
    processes = harness.Harness(work, harness.loopback_env(), listener)
    samples = {}
    failure = ''
    try:
        failure = processes.start_plan(system.plan(os.path.join(work, 'params.yaml')))
        began = time.monotonic()
        end = began + 60.0 * args.minutes
        next_sample = began
        times = []
        while not failure and time.monotonic() < end:
            listener.spin(0.2)
            failure = processes.dead()
            if time.monotonic() >= next_sample:
                next_sample += args.every
                times.append(time.monotonic() - began)
                for name, process in processes.processes.items():
                    samples.setdefault(name, []).append(rss_mib(process.pid))
                line = ', '.join(f'{n} {v[-1]:.1f}' for n, v in samples.items())
                print(f'[{time.strftime("%H:%M:%S")}] RSS MiB: {line}; cycles '
                      f'{len(rows)}', flush=True)
    finally:
        codes = processes.close()
    cycles = sorted(rows)
    if cycles and cycles != list(range(cycles[0], cycles[-1] + 1)):
        failure = failure or 'a cycle is missing from /crawler/progress'
    errors = [v.rel_error for v in rows.values()]
    print(f'{len(cycles)} cycles at {args.rate:g} setpoints/s in '
          f'{60.0 * args.minutes:.0f} s (one cycle per {params["gait.period"]:g} s); worst '
          f'relative error against the closed form {max(errors, default=float("nan")):.2g}; '
          f'exit codes {codes}')
    samples_per_cycle = Schedule.of(schema.build_stroke(params), args.rate).samples
    # every check prints its figures; the first failure is the one reported
    checks = [_latency_check(latencies, int(args.latency_warm_up * args.rate),
                             args.max_latency_ms),
              _bag_check(params['recorder.output'],
                         max(cycles, default=0) * samples_per_cycle + 1)]
    failure = failure or next((c for c in checks if c), '')
    reference = next((i for i, t in enumerate(times) if t >= args.warm_up), 0)
    for name, values in samples.items():
        warm = values[min(reference, len(values) - 1)]
        growth = max(values[reference:], default=values[0]) - warm
        print(f'{name:15s} first {values[0]:7.1f} MiB, after warm-up {warm:7.1f}, '
              f'last {values[-1]:7.1f}, max growth {growth:+.1f} MiB')
        if growth > args.max_growth:
            failure = failure or f'{name} grew by {growth:.1f} MiB'
    if failure:
        print(f'soak: FAILED: {failure} (logs in {work})', file=sys.stderr)
        return 1
    print(f'soak: ok (logs and bag in {work})')
    return 0


def watch_latency(listener) -> array:
    """Collect stamp-to-receipt delays [ns] of /crawler/odom (DDS's received timestamp)."""
    from crawler_ros.nodes.drain import drain
    from crawler_ros.nodes.qos import STATE_QOS
    from nav_msgs.msg import Odometry
    latencies = array('q')

    def on_odom(data, info):
        latencies.append(info['received_timestamp'] - header_stamp_ns(data))

    def on_message(data, info):
        on_odom(data, info)
        drain(subscription, on_odom)  # a burst in one executor turn: we must keep up
    subscription = listener.node.create_subscription(Odometry, '/crawler/odom', on_message,
                                                     STATE_QOS, raw=True)
    return latencies


def _latency_check(latencies, skip: int, bound_ms: float) -> str:
    """Print the latency after the warm-up; '' if its max is within bound_ms."""
    values = np.frombuffer(latencies, dtype=np.int64)[skip:] * 1e-6
    if not len(values):
        return 'no odometry received after the warm-up'
    late = int((values > bound_ms).sum())
    print(f'latency, stamp to odometry receipt, {len(values)} samples after the first '
          f'{skip}: p50 {np.percentile(values, 50):.3f} ms, p99 '
          f'{np.percentile(values, 99):.3f} ms, p99.9 {np.percentile(values, 99.9):.3f} ms, '
          f'max {values.max():.3f} ms; {late} above {bound_ms:g} ms')
    return f'latency max {values.max():.1f} ms > {bound_ms:g} ms' if late else ''


def _bag_check(path: str, expected: int) -> str:
    """Every setpoint up to the last reported cycle must be in the bag; '' if so."""
    from crawler_ros import bag
    try:
        topics = {t: bag.summary(path).topic(t) for t in ('/crawler/setpoints',
                                                            '/crawler/odom')}
    except bag.BagError as error:
        return f'the bag is unreadable: {error}'
    counts = {t: (s.count if s else 0) for t, s in topics.items()}
    print(f'bag {path}: ' + ', '.join(f'{t} {c}' for t, c in counts.items()))
    print(f'setpoints up to the last reported cycle: {expected}')
    return '' if min(counts.values()) >= expected else 'the bag misses setpoints'


if __name__ == '__main__':
    sys.exit(main())
