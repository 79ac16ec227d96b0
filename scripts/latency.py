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
Real-time latency at 1 kHz, hop by hop: `crawler bench`'s runs, alone (docs/benchmarks.md).

Runs `crawler_ros.bench._latency_once` --runs times (--seconds each) and prints a line per
run: p50, p99, max, lost and the hops (gait, to_reader, simulator, to_listener). `--fifo`
puts this process, the simulator and the gait generator at SCHED_FIFO priority 20 (every
thread; root or CAP_SYS_NICE), to tell CPU contention from the rest.
"""

import argparse
import json
import os
import subprocess
import sys
import threading
import time

from crawler_ros import bench

PRIORITY = 20


def prioritise(done: set):
    """Put every thread of the bench's simulator and gait generator at SCHED_FIFO."""
    while True:
        for name in ('simulator', 'gait_generator'):
            found = subprocess.run(['pgrep', '-f', f'lib/crawler_ros/{name} --ros-args'],
                                   capture_output=True, text=True).stdout.split()
            for pid in found:
                if pid not in done and int(pid) in children():
                    done.add(pid)
                    subprocess.run(['chrt', '-a', '-f', '-p', str(PRIORITY), pid],
                                   capture_output=True)
        time.sleep(0.05)


def children() -> set:
    """Pids of the processes this one started (the harness starts them in sessions)."""
    mine = str(os.getpid())
    out = subprocess.run(['ps', '-eo', 'pid,ppid'], capture_output=True, text=True).stdout
    return {int(p) for p, parent in (line.split() for line in out.splitlines()[1:])
            if parent == mine}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--runs', type=int, default=5)
    parser.add_argument('--seconds', type=float, default=bench.LATENCY_SECONDS)
    parser.add_argument('--rate', type=int, default=1000)
    parser.add_argument('--fifo', action='store_true', help='SCHED_FIFO for the real-time path')
    parser.add_argument('--json', default=None, help='write the runs to this file')
    args = parser.parse_args(argv)
    if args.fifo:
        # before any thread exists: DDS's threads inherit the policy
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(PRIORITY))
        threading.Thread(target=prioritise, args=(set(),), daemon=True).start()
    runs = []
    for run in range(args.runs):
        load = ' '.join(open('/proc/loadavg').read().split()[:3])
        result = bench._latency_once(args.rate, args.seconds)
        result['load'] = load
        runs.append(result)
        hops = ', '.join(f"{k} {v['p50_ms']}/{v['p99_ms']}/{v['max_ms']}"
                         for k, v in result['hops'].items())
        print(f"run {run}: load {load}; p50 {result['p50_ms']} ms, p99 {result['p99_ms']} "
              f"ms, max {result['max_ms']} ms, lost {result['lost']}; hops p50/p99/max "
              f"[ms]: {hops}; worst {result['worst']}", flush=True)
    if args.json:
        with open(args.json, 'w') as out:
            json.dump(runs, out, indent=1)
    return 0


if __name__ == '__main__':
    sys.exit(main())
