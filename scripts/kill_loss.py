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
What a SIGKILL of the recorder loses, and where: the flush, the recorder's backlog, or before.

Runs the four nodes in real time (the default breather at 200 setpoints/s, endless), then
again and again: SIGKILL the recorder after --seconds (+- 2 s), repair its bag, and take the last
setpoint the bag kept. With K the kill (wall clock), H that setpoint's stamp (the gait's
schedule) and R its receive time (the bag's log time: DDS's reception at the recorder):
K - R is what the recorder lost of what it had received (its flush interval plus its own
backlog), R - H what came late to it (the generator's lateness and the transport). A
new recorder is started on a new bag each time, and killed only once it has caught up
with the writers' histories (its `recorder/recorded` within 0.2 s of the wall clock).
--hogs N adds N busy loops.

    python scripts/kill_loss.py --kills 10 --hogs 2
"""

import argparse
import json
import multiprocessing
import os
import random
import sys
import tempfile
import time


def hog(stop):
    while not stop.is_set():
        pass


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--kills', type=int, default=10)
    parser.add_argument('--seconds', type=float, default=8.0,
                        help='recording before a kill, on average (uniform +- 2 s)')
    parser.add_argument('--hogs', type=int, default=0, help='busy loops beside the nodes')
    args = parser.parse_args()
    import dataclasses
    from crawler_ros import harness, system
    from crawler_ros.bag import read_raw, repair
    from crawler_ros.bag.completeness import header_stamp_ns
    from crawler_ros.core import params as schema
    work = tempfile.mkdtemp(prefix='kill-loss-')
    params = schema.resolve({'gait.cycles': 0})
    plan = {p.executable: p for p in system.plan('')}
    listener = harness.Listener('kill_loss')
    processes = harness.Harness(work, harness.loopback_env(), listener)
    stop = multiprocessing.Event()
    hogs = [multiprocessing.Process(target=hog, args=(stop,), daemon=True)
            for _ in range(args.hogs)]
    for process in hogs:
        process.start()

    def start(name, bag=''):
        path = os.path.join(work, f'{name}.yaml')
        harness.params_file(dict(params, **{'recorder.output': bag}), path)
        processes.start(name, harness.command(dataclasses.replace(plan[name],
                                                                  params_file=path)))
    from crawler_ros.nodes.qos import LATCHED_QOS
    from std_msgs.msg import Header
    recorded = []
    listener.node.create_subscription(
        Header, '/crawler/recorder/recorded',
        lambda msg: recorded.append(msg.stamp.sec + msg.stamp.nanosec * 1e-9), LATCHED_QOS)

    def caught_up(within: float) -> bool:
        return bool(recorded) and recorded[-1] > time.time() - within
    try:
        for name in ('estimator', 'simulator', 'gait_generator'):
            start(name)
        for kill in range(args.kills):
            bag = os.path.join(work, f'bag{kill}')
            recorded.clear()
            start('recorder', bag)
            # a new recorder gets the writers' histories first (10 000 samples a stream):
            # killed before it caught up, it loses its backlog, which is not the flush's
            failure = processes.wait(lambda: caught_up(0.2), 60.0, 'the recorder caught up')
            if failure:
                print(json.dumps({'kill': kill, 'error': failure}), flush=True)
                return 1
            # a kill at any phase of the writer's flushes
            processes.wait(lambda: False, args.seconds + random.uniform(-2.0, 2.0), 'recording')
            killed = time.time()
            processes.kill('recorder')
            repair(bag)
            last = max(((stamp, header_stamp_ns(data)) for _, _, stamp, data
                        in read_raw(bag, ['/crawler/setpoints'])), default=None)
            if last is None:
                print(json.dumps({'kill': kill, 'error': 'no setpoint in the bag'}), flush=True)
                continue
            received, stamped = last[0] / 1e9, last[1] / 1e9
            print(json.dumps({'kill': kill, 'hogs': args.hogs,
                              'lost_s': round(killed - stamped, 3),
                              'lost_after_receipt_s': round(killed - received, 3),
                              'late_at_receipt_s': round(received - stamped, 3)}), flush=True)
    finally:
        stop.set()
        processes.close()
    return 0


if __name__ == '__main__':
    sys.exit(main())
