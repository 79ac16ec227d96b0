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
Faults in a running system: each node SIGKILLed and restarted, the simulator stopped.

The four nodes run as processes, in real time at the default 200 setpoints/s (the dry
breather of config/crawler.yaml, 0.05 m per cycle by (3.15)), on this test run's own
ROS domain; a listener here reads /diagnostics and /crawler/progress. The faults are
applied one after another to the same system, the order of the tests below.

A vanished or stopped peer is reported through its heartbeat's QoS events (a liveliness
lease of LEASE s, crawler_ros.nodes.liveness.PeerWatch): the waits for it are a few seconds.
"""

import dataclasses
import os
import signal
import sys
import time

from crawler_ros import harness, system as description
from crawler_ros.bag import read_raw, repair
from crawler_ros.core import params as schema
from crawler_ros.nodes import hearing
from crawler_ros.nodes.liveness import LEASE
import pytest

NODES = tuple(spec.executable for spec in description.NODES)
PER_CYCLE = 0.05  # (3.15) for the default breather and dry law
LOSS_BOUND = 1.5  # a killed recorder loses its open split: about a second, plus slack
# the lease, a diagnostics period (1 s) and slack for a loaded machine
NOTICE = LEASE + 4.0
# a restarted recorder deaf to the running writers notices it and heals itself within
# DEAF_AFTER + CHECK + HEAL_WAIT + CHECK (9 s, nodes/hearing.py); then it records the
# writers' histories (10 000 samples a stream) at once: the bound, with slack for load
RECORDS_WITHIN = hearing.DEAF_AFTER + hearing.HEAL_WAIT + 2 * hearing.CHECK + 20.0


class System:
    """The four node processes (crawler_ros.harness) and a listener; `start` (re)starts one."""

    def __init__(self, work):
        self.work = work
        # the bag keeps /diagnostics too: it tells what each node saw when a test fails
        self.params = schema.resolve({'gait.cycles': 0, 'recorder.output': '',
                                      'recorder.topics': '/diagnostics'})
        self.bags = []
        self.listener = harness.Listener('fault_listener')
        self.listener.watch_diagnostics()
        self.listener.watch_progress()
        self.harness = harness.Harness(work, harness.loopback_env(), self.listener)
        self.plan = {p.executable: p for p in description.plan('')}
        self.statuses = self.listener.statuses   # (monotonic time, name, level, message, values)

    @property
    def progress(self):
        """(monotonic time, values) of every progress status so far."""
        return [(t, v) for t, _, v in self.listener.progress]

    @property
    def node(self):
        return self.listener.node

    def start(self, name):
        params = dict(self.params)
        if name == 'recorder':
            params['recorder.output'] = os.path.join(self.work, f'bag{len(self.bags)}')
            self.bags.append(params['recorder.output'])
        path = os.path.join(self.work, f'{name}.yaml')
        harness.params_file(params, path)
        process = dataclasses.replace(self.plan[name], params_file=path)
        self.harness.start(name, harness.command(process))

    def wait(self, condition, timeout, what):
        failure = self.harness.wait(condition, timeout, what, ignore=NODES)
        assert not failure, f'{failure} (logs in {self.work})'

    def restart(self, name):
        """
        Start `name` again at once; return when.

        Each test restarts a node once the others noticed its death (or at once, for the
        recorder): no wait stands in for a condition. The data goes over UDP, so a
        restart takes over no SHM port of the killed process (config/fastdds.xml).
        """
        restarted = time.monotonic()
        self.start(name)
        return restarted

    def alive(self, *names):
        return all(self.harness.processes[n].poll() is None for n in names)

    def kill(self, name, sig=signal.SIGKILL):
        return self.harness.kill(name, sig)

    def cycles_after(self, moment):
        return [v for t, v in self.progress if t > moment]

    def warned(self, node, words, after):
        return any(t > after and name.startswith(f'/crawler/{node}') and level != b'\x00'
                   and words in message for t, name, level, message, _ in self.statuses)

    def reported_gone(self, node, peer, after, gone=True):
        """Tell whether `node` listed (or, gone=False, no longer listed) `peer` as gone."""
        return any(t > after and name.startswith(f'/crawler/{node}')
                   and (f'/crawler/{peer}' in values.get('peers_gone', '').split()) == gone
                   for t, name, _, _, values in self.statuses)

    def latest(self, node, after=0.0):
        found = [v for t, name, _, _, v in self.statuses
                 if t > after and name.startswith(f'/crawler/{node}')]
        return found[-1] if found else None

    def close(self):
        self.harness.close(20.0)


@pytest.fixture(scope='module')
def system(tmp_path_factory):
    running = System(str(tmp_path_factory.mktemp('faults')))
    try:
        for name in NODES[:-1]:
            running.start(name)
        running.wait(lambda: running.harness.matched('/crawler', True), 30.0,
                     'the recorder, estimator and simulator came up')
        running.start('gait_generator')
        running.wait(lambda: len(running.progress) >= 2, 30.0, 'two cycles reported')
        yield running
    finally:
        running.close()


def assert_exact(rows):
    for row in rows:
        assert row.measured == pytest.approx(PER_CYCLE, rel=1e-9), row


def test_sigstop_of_the_simulator_loses_no_setpoint(system):
    stopped = system.kill('simulator', signal.SIGSTOP)
    system.wait(lambda: system.warned('estimator', 'no odometry', stopped), NOTICE,
                'the estimator reports the silence')
    # a stopped process asserts no liveliness: its lease runs out
    system.wait(lambda: system.reported_gone('estimator', 'simulator', stopped), NOTICE,
                'the estimator reports the simulator gone')
    resumed = system.kill('simulator', signal.SIGCONT)
    system.wait(lambda: system.reported_gone('estimator', 'simulator', resumed, gone=False),
                NOTICE, 'the estimator sees the simulator alive again')
    system.wait(lambda: len(system.cycles_after(resumed)) >= 2, 20.0, 'cycles after SIGCONT')
    # reliable QoS held the setpoints sent meanwhile: integrated late, none lost
    system.wait(lambda: system.latest('simulator', resumed + 1.0) is not None
                and system.latest('estimator', resumed + 1.0) is not None, 10.0,
                'diagnostics after SIGCONT')
    simulator = system.latest('simulator', resumed + 1.0)
    assert simulator is not None and int(simulator['lost']) == 0, simulator
    assert int(simulator['dropped']) == 0
    estimator = system.latest('estimator', resumed + 1.0)
    assert int(estimator['missed_cycles']) == 0, estimator
    assert_exact(system.cycles_after(stopped))
    assert system.alive(*NODES)


def test_simulator_killed_and_restarted(system):
    killed = system.kill('simulator')
    system.wait(lambda: system.warned('estimator', 'no odometry', killed), NOTICE,
                'the estimator reports the missing odometry')
    system.wait(lambda: system.reported_gone('estimator', 'simulator', killed), NOTICE,
                'the estimator reports the simulator gone')
    assert system.alive('recorder', 'estimator', 'gait_generator')
    restarted = system.restart('simulator')
    # the new simulator replays the setpoints' history from x1 = 0: the estimator sees
    # time go back, resynchronises and goes on at the next whole cycle
    system.wait(lambda: len(system.cycles_after(restarted)) >= 2, 30.0,
                'cycles after the restart')
    assert_exact(system.cycles_after(restarted))
    system.wait(lambda: int((system.latest('estimator', restarted) or {}).get('resyncs', 0))
                >= 1, 5.0, 'the estimator counts the resynchronisation')


def test_gait_generator_killed_and_restarted(system):
    before = max(v.cycle for _, v in system.progress)
    killed = system.kill('gait_generator')
    try:
        system.wait(lambda: system.warned('simulator', 'no setpoint', killed), NOTICE,
                    'the simulator reports the missing setpoints')
        system.wait(lambda: system.reported_gone('simulator', 'gait_generator', killed),
                    NOTICE, 'the simulator reports the gait generator gone')
        assert system.alive('recorder', 'estimator', 'simulator')
    finally:   # the later tests need it, whatever failed here
        restarted = system.restart('gait_generator')
    system.wait(lambda: len(system.cycles_after(restarted)) >= 2, 30.0,
                'cycles after the restart')
    rows = system.cycles_after(restarted)
    assert_exact(rows)
    # a new run of the stroke: numbered on, not reported as the old cycles again
    numbers = [r.cycle for r in rows]
    assert min(numbers) > before and numbers == sorted(set(numbers)), numbers


def test_estimator_killed_and_restarted(system):
    killed = system.kill('estimator')
    try:
        # its heartbeat's lease runs out: the gait generator says so within seconds
        system.wait(lambda: system.warned('gait_generator', 'lost /crawler/estimator', killed),
                    NOTICE, 'the gait generator reports the estimator gone')
        assert system.alive('recorder', 'simulator', 'gait_generator')
    finally:
        restarted = system.restart('estimator')
    system.wait(lambda: any(t > restarted + 1.0 for t, _ in system.progress), 30.0,
                'cycles after the restart')
    assert_exact(system.cycles_after(restarted))


def test_recorder_killed_keeps_all_but_the_last_second(system):
    bag = system.bags[-1]
    killed_wall = time.time()
    killed = system.kill('recorder')
    # the others go on: each publishes its /diagnostics after the kill
    system.wait(lambda: all(system.latest(n, killed + 1.0) for n in NODES if n != 'recorder'),
                NOTICE, 'the other nodes report after the kill')
    assert system.alive('estimator', 'simulator', 'gait_generator')
    repair(bag)
    stamps = [stamp for _, _, stamp, _ in read_raw(bag, ['/crawler/setpoints'])]
    assert stamps, "no setpoint in the killed recorder's bag"
    assert max(stamps) / 1e9 > killed_wall - LOSS_BOUND, (max(stamps) / 1e9, killed_wall)
    restarted = system.restart('recorder')
    # a single start: if it is deaf, the recorder heals itself (nodes/hearing.py)
    system.wait(lambda: int((system.latest('recorder: bag', restarted) or {}).get(
        'messages', 0)) > 1000, RECORDS_WITHIN, 'the restarted recorder records')
    said = system.latest('recorder: bag', restarted)
    assert said['hearing'] in (hearing.OK, hearing.HEALED), said
    if said['hearing'] == hearing.HEALED:
        print(f'test_faults: the restarted recorder healed itself: {said}', file=sys.stderr)
    assert system.alive(*NODES)
