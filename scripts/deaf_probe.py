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
Does a process restarted after a SIGKILL hear the running writers, and what heals it?

Fast DDS 2.14's shared memory after a SIGKILL (eProsima/Fast-DDS#5053; docs/reliability.md,
Faults) leaves some restarted readers deaf. This runs the simulator, the estimator and the
gait generator (real time, endless) and an `ear`: a process that reads /crawler/setpoints,
/crawler/odom, /crawler/gait and the three heartbeats with the recorder's QoS. The ear is
SIGKILLed and restarted again and again, after a delay drawn from --delays. Each start
prints JSON lines: when it first heard each topic, what its heartbeat readers' QoS events
said, and, when no setpoint came in --deaf seconds, which heal made it hear: new readers,
a new node in the same context, a new context beside the old one (a new participant).

    python scripts/deaf_probe.py --restarts 100 --delays 0 1 3.5 > probe.jsonl
"""

import argparse
import functools
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time

HEALS = ('readers', 'node', 'context')


def say(**fields):
    print(json.dumps(dict(fields, t=round(time.monotonic(), 3))), flush=True)


class Ear:
    """The recorder's readers, made in a node of a context; remade as a heal asks."""

    def __init__(self, args):
        import rclpy
        from crawler_ros import dds
        dds.use_profile()
        self.rclpy = rclpy
        self.args = args
        self.heard = {}
        self.heal = 'none'
        self.contexts = []
        self.nodes = []
        self.executors = []
        self.subscriptions = []
        self._context()
        self._readers()

    def _context(self):
        from rclpy.executors import SingleThreadedExecutor
        context = self.rclpy.context.Context()
        self.rclpy.init(context=context)
        self.contexts.append(context)
        self.executors.append(SingleThreadedExecutor(context=context))
        self._node()

    def _node(self):
        context = self.contexts[-1]
        node = self.rclpy.create_node(f'ear{len(self.nodes)}', namespace='crawler',
                                      context=context)
        self.nodes.append(node)
        self.executors[-1].add_node(node)

    def _readers(self):
        from crawler_ros.nodes.liveness import ALIVE_QOS
        from crawler_ros.nodes.qos import LATCHED_QOS, SETPOINT_QOS
        from nav_msgs.msg import Odometry
        from rclpy.event_handler import SubscriptionEventCallbacks
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Empty, String
        node = self.nodes[-1]
        for sub in self.subscriptions:
            sub[0].destroy_subscription(sub[1])
        self.subscriptions = []
        for topic, msgtype, qos in (('/crawler/setpoints', JointState, SETPOINT_QOS),
                                    ('/crawler/odom', Odometry, SETPOINT_QOS),
                                    ('/crawler/gait', String, LATCHED_QOS)):
            self.subscriptions.append((node, node.create_subscription(
                msgtype, topic, functools.partial(self._on, topic), qos, raw=True)))
        for peer in ('simulator', 'estimator', 'gait_generator'):
            topic = f'/crawler/{peer}/_alive'
            events = SubscriptionEventCallbacks(
                liveliness=functools.partial(self._event, topic, 'liveliness'),
                deadline=functools.partial(self._event, topic, 'deadline'),
                matched=functools.partial(self._event, topic, 'matched'))
            self.subscriptions.append((node, node.create_subscription(
                Empty, topic, functools.partial(self._on, topic), ALIVE_QOS,
                event_callbacks=events)))

    def _on(self, topic, msg):
        if topic not in self.heard:
            self.heard[topic] = time.monotonic()
            say(event='first', topic=topic, heal=self.heal)

    def _event(self, topic, kind, event):
        fields = {k: getattr(event, k) for k in dir(event)
                  if not k.startswith('_') and isinstance(getattr(event, k), int)}
        say(event=kind, topic=topic, heal=self.heal, **fields)

    def _graph(self):
        node = self.nodes[-1]
        return {'nodes': sorted(n for n, _ in node.get_node_names_and_namespaces()),
                'setpoint_publishers': [i.node_name for i in
                                        node.get_publishers_info_by_topic('/crawler/setpoints')]}

    def spin(self, seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            for executor in self.executors:
                executor.spin_once(timeout_sec=0.01)

    def run(self):
        self.heal = 'none'
        say(event='start', pid=os.getpid())
        self.spin(self.args.deaf)
        if '/crawler/setpoints' in self.heard:
            self.spin(1e9)  # until killed
        say(event='deaf', heard=sorted(self.heard), graph=self._graph())
        for heal in HEALS:
            self.heal = heal
            self.heard.clear()
            if heal == 'readers':
                self._readers()
            elif heal == 'node':
                self._node()
                self._readers()
            else:
                self._context()
                self._readers()
            say(event='heal', heal=heal)
            self.spin(self.args.deaf)
            if '/crawler/setpoints' in self.heard:
                say(event='healed', heal=heal)
                break
        else:
            say(event='not_healed', graph=self._graph())
        self.spin(1e9)


def run_probe(args):
    from crawler_ros import harness, system
    from crawler_ros.core import params as schema
    work = tempfile.mkdtemp(prefix='deaf-probe-')
    env = harness.loopback_env(os.environ.get('ROS_DOMAIN_ID', '48'))
    params = schema.resolve({'gait.cycles': 0})
    path = os.path.join(work, 'params.yaml')
    harness.params_file(params, path)
    if args.profile:
        env['FASTRTPS_DEFAULT_PROFILES_FILE'] = env['FASTDDS_DEFAULT_PROFILES_FILE'] = \
            os.path.abspath(args.profile)
    rng = random.Random(args.seed)
    plan = [p for p in system.plan(path, record=False)]

    def start_system(generation):
        started = harness.Harness(os.path.join(work, str(generation)), env)
        os.makedirs(started.work)
        for process in plan:
            started.start(process.executable, harness.command(process))
        return started
    generation = 0
    processes = start_system(generation)
    ear_cmd = [sys.executable, os.path.abspath(__file__), '--ear', '--deaf', str(args.deaf)]
    out = open(os.path.join(work, 'ear.jsonl'), 'a')
    print(json.dumps({'event': 'probe', 'work': work, 'pid': os.getpid()}), flush=True)
    try:
        time.sleep(5.0)
        for restart in range(args.restarts):
            ear = subprocess.Popen(ear_cmd, stdout=subprocess.PIPE, stderr=out, env=env,
                                   text=True, start_new_session=True)
            lines = []
            deadline = time.monotonic() + args.deaf * (len(HEALS) + 1) + 10.0
            verdict = 'timeout'
            started = time.monotonic()
            while time.monotonic() < deadline:
                line = ear.stdout.readline()
                if not line:
                    break
                record = json.loads(line)
                lines.append(record)
                if record['event'] == 'first' and record['topic'] == '/crawler/setpoints' \
                        and record['heal'] == 'none':
                    verdict = 'heard'
                    time.sleep(rng.uniform(0.5, 2.0))
                    break
                if record['event'] in ('healed', 'not_healed'):
                    verdict = record['event'] + ':' + record.get('heal', '')
                    break
            delay = rng.choice(args.delays)
            ear.kill()
            ear.wait()
            killed = time.monotonic()
            print(json.dumps({'event': 'restart', 'n': restart, 'verdict': verdict,
                              'generation': generation,
                              'seconds': round(killed - started, 2), 'next_delay': delay,
                              'lines': lines if verdict != 'heard' else lines[:8]}),
                  flush=True)
            out.flush()
            if verdict != 'heard':
                # a writer wedged by the kill stays so: start the system again
                if args.stacks:
                    for name, process in processes.processes.items():
                        subprocess.run(['gdb', '-p', str(process.pid), '-batch', '-ex',
                                        'thread apply all bt 12'], timeout=60,
                                       stdout=open(os.path.join(
                                           processes.work, f'{name}.stacks'), 'w'),
                                       stderr=subprocess.DEVNULL)
                processes.close()
                generation += 1
                processes = start_system(generation)
                time.sleep(5.0)
            time.sleep(delay)
    finally:
        processes.close()


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--ear', action='store_true', help=argparse.SUPPRESS)
    parser.add_argument('--deaf', type=float, default=5.0,
                        help='seconds without a setpoint that make a start deaf')
    parser.add_argument('--restarts', type=int, default=50)
    parser.add_argument('--delays', type=float, nargs='+', default=[0.0, 1.0, 3.5],
                        help='seconds from a kill to the restart, drawn at random')
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--profile', help='the Fast DDS profile of every process '
                        '(default: config/fastdds.xml)')
    parser.add_argument('--stacks', action='store_true',
                        help="after a deaf start, save every node's threads (gdb)")
    args = parser.parse_args()
    if args.ear:
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        Ear(args).run()
    else:
        run_probe(args)


if __name__ == '__main__':
    main()
