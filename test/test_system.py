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
The whole system as separate processes, started from the ament index executables.

Each stroke family runs through `crawler run` in fast mode and in real time; the
per-cycle displacements must equal `crawler simulate`'s (docs/interfaces.md: to 1e-12
relative; here they are the same floating-point numbers). Both share the core, so a core
error would cancel there: every cycle of the families with an exact closed form is also
checked against it (computed here from the theory alone, no kernel) to 1e-12 relative.
The sliding square wave on 8 segments and the peristaltic wave have none (their oracles,
the continuum limit and the mirror, are in test_theory.py).
"""

import contextlib
import io
import json
import os
import subprocess

from ament_index_python.packages import get_package_prefix
from crawler_ros.core import params as schema
from crawler_ros.core import theory as th
from oracles import table1_over_schedule
import pytest

CRAWLER = os.path.join(get_package_prefix('crawler_ros'), 'lib', 'crawler_ros', 'crawler')

FAMILIES = {
    'breathing_dry': ['gait.type=breathing'],
    'breathing_bingham': ['gait.type=breathing', 'body.segments=3', 'friction.mu_minus=2.0',
                          'friction.mu_plus=0.5', 'gait.amplitude=-0.2'],
    'constant_length': ['gait.type=constant_length', 'body.segments=2',
                        'friction.tau_plus=0.0', 'friction.mu_plus=1.0'],
    'composite_stride': ['gait.type=composite_stride', 'body.segments=2'],
    # 16 segments: the N-segment stick-slip ansatz balances (docs/paper-notes.md 2.4)
    'square_wave_stick_slip': ['gait.type=square_wave', 'body.segments=16',
                               'gait.wave_width=0.125', 'gait.wave_speed=2.0'],
    'square_wave_sliding': ['gait.type=square_wave', 'body.segments=8', 'gait.wave_speed=2.0',
                            'friction.tau_minus=0.0', 'friction.tau_plus=0.0',
                            'friction.mu_minus=4.0', 'friction.mu_plus=1.0'],
    'peristaltic_wave': ['gait.type=peristaltic_wave', 'body.segments=6',
                         'gait.wave_width=0.5', 'gait.wave_speed=1.0',
                         'friction.mu_minus=1.0'],
}


# docs/interfaces.md: a cycle is exact to 1e-12 relative
EXACT = 1e-12
# In real time as well: the three whose timing differs most (a rate-dependent law, legs of
# their own, N segments); every family runs real time with CRAWLER_SYSTEM=full
# (`make system`). Real time and fast mode integrate the same setpoints: only the clock
# that paces them differs.
REAL_TIME = (sorted(FAMILIES) if os.environ.get('CRAWLER_SYSTEM') == 'full' else
             ['breathing_bingham', 'composite_stride', 'peristaltic_wave'])


def exact_cycle(family: str, params: dict):
    """Return one cycle's displacement [m] by the paper alone, or None (no exact form)."""
    stroke, friction = schema.build_stroke(params), schema.build_friction(params)
    rate = params['gait.rate']
    if family == 'breathing_dry':
        return th.eq_3_15(params['gait.amplitude'], friction.alpha)             # (3.15)
    if family == 'breathing_bingham':
        return table1_over_schedule(stroke, friction, rate)                      # Table 1
    if family == 'constant_length':
        return table1_over_schedule(stroke, friction, rate, segment=0)           # sec. 3.2
    if family == 'composite_stride':
        return th.eq_3_26(params['gait.stride_delta'], params['gait.stride_lambda'],
                          params['gait.stride_h'], friction.alpha)               # (3.26)
    if family == 'square_wave_stick_slip':
        return th.eq_4_7(params['gait.wave_width'], params['gait.wave_epsilon'])  # (4.7)
    return None


def assert_exact(family: str, params: dict, cycles: list):
    """Assert every cycle equals the family's closed form to EXACT, where it has one."""
    want = exact_cycle(family, params)
    if want is None:
        assert family in ('square_wave_sliding', 'peristaltic_wave')
        return
    assert cycles and want != 0.0
    for cycle in cycles:
        assert abs(cycle['displacement'] - want) <= EXACT * abs(want), (family, cycle, want)


def crawler(*args, timeout=120):
    result = subprocess.run([CRAWLER, *args], capture_output=True, text=True, timeout=timeout)
    assert result.returncode == 0, result.stdout + result.stderr
    return json.loads(result.stdout)


def sets(family):
    return [arg for item in FAMILIES[family] for arg in ('--set', item)] + [
        '--set', 'gait.rate=40.0']


@pytest.fixture(scope='module')
def simulated():
    """`crawler simulate` of each family, in this process (test_cli runs it as a process)."""
    from crawler_ros import cli
    results = {}
    for family in FAMILIES:
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            assert cli.main(['simulate', '--cycles', '2', '--json', *sets(family)]) == 0
        results[family] = json.loads(out.getvalue())
    return results


@pytest.mark.parametrize('family', sorted(FAMILIES))
def test_simulate_meets_the_closed_form(family, simulated):
    assert_exact(family, simulated[family]['params'], simulated[family]['cycles'])


@pytest.mark.parametrize('family', sorted(FAMILIES))
def test_fast_mode_matches_simulate(family, simulated, tmp_path):
    run = crawler('run', '--cycles', '2', '--fast', '--json', '--bag', str(tmp_path / 'bag'),
                  *sets(family))
    expected = [c['displacement'] for c in simulated[family]['cycles']]
    assert [c['displacement'] for c in run['cycles']] == expected
    assert_exact(family, simulated[family]['params'], run['cycles'])


@pytest.mark.parametrize('family', REAL_TIME)
def test_real_time_matches_simulate(family, simulated, tmp_path):
    run = crawler('run', '--cycles', '2', '--json', '--bag', str(tmp_path / 'bag'),
                  *sets(family))
    expected = [c['displacement'] for c in simulated[family]['cycles']]
    assert [c['displacement'] for c in run['cycles']] == expected
    assert run['prediction'] == simulated[family]['prediction']
    assert_exact(family, simulated[family]['params'], run['cycles'])


def test_run_reports_a_bad_parameter_in_one_line(tmp_path):
    result = subprocess.run([CRAWLER, 'run', '--set', 'gait.wave_width=2.0', '--set',
                             'gait.type=square_wave'], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 2
    assert result.stderr.count('\n') == 1 and 'delta must be < L' in result.stderr


def test_two_crawlers_side_by_side_in_one_domain(simulated, tmp_path):
    """Each in its namespace: its bag holds only its own robot, its table is exact."""
    from crawler_ros import bag, harness
    from crawler_ros.bag.info import bag_info
    from crawler_ros.bag.reestimate import reestimate
    robots = {'r1': 'breathing_dry', 'r2': 'composite_stride'}
    processes = harness.Harness(str(tmp_path), harness.loopback_env())
    try:
        for robot, family in robots.items():
            processes.start(robot, [CRAWLER, 'run', '--namespace', robot, '--cycles', '2',
                                    '--json', '--bag', str(tmp_path / robot), *sets(family)],
                            output=True)
        assert not processes.wait(lambda: all(p.poll() is not None for p in
                                              processes.processes.values()),
                                  120.0, 'both runs', ignore=robots)
    finally:
        codes = processes.close()
    assert codes == {'r1': 0, 'r2': 0}, [open(p.log_path).read()[-500:]
                                         for p in processes.processes.values()]
    for robot, family in robots.items():
        run = json.loads(processes.output(robot))
        expected = [c['displacement'] for c in simulated[family]['cycles']]
        assert [c['displacement'] for c in run['cycles']] == expected, robot
        assert_exact(family, simulated[family]['params'], run['cycles'])
        topics = [t.name for t in bag.summary(tmp_path / robot).topics]
        assert all(t.startswith(f'/{robot}/') for t in topics), topics
        assert {f'/{robot}/setpoints', f'/{robot}/odom', f'/{robot}/gait'} <= set(topics)
        info = bag_info(tmp_path / robot)
        assert info['namespace'] == f'/{robot}' and info['cycles'] == 2, info
        assert info['gait']['type'] == simulated[family]['params']['gait.type']
        assert reestimate(tmp_path / robot).identical


def test_a_second_clock_source_is_refused(tmp_path):
    """One /clock per graph: `crawler run --fast` and a fast simulator refuse a second."""
    from crawler_ros import harness, system
    from crawler_ros.nodes.qos import SETPOINT_QOS
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    listener = harness.Listener('rival_clock')
    listener.node.create_publisher(Clock, '/clock', 10)
    processes = harness.Harness(str(tmp_path), harness.loopback_env(), listener)
    try:
        result = subprocess.run([CRAWLER, 'run', '--fast', '--cycles', '1', '--no-bag'],
                                capture_output=True, text=True, timeout=60)
        assert result.returncode == 2, result.stderr
        assert result.stderr.count('\n') == 1, result.stderr
        assert '/clock is already published' in result.stderr
        assert '/rival_clock' in result.stderr
        # as the launch file starts it: the simulator exits at its first setpoint
        harness.params_file(schema_defaults(), str(tmp_path / 'params.yaml'))
        simulator = next(p for p in system.plan(str(tmp_path / 'params.yaml'), 'r9', fast=True)
                         if p.executable == 'simulator')
        process = processes.start('simulator', harness.command(simulator))
        setpoints = listener.node.create_publisher(JointState, '/r9/setpoints', SETPOINT_QOS)
        assert not processes.wait(lambda: setpoints.get_subscription_count() > 0, 30.0,
                                  'the simulator to subscribe')
        setpoints.publish(JointState(name=['segment_0'], position=[1.0]))
        assert not processes.wait(lambda: process.poll() is not None, 30.0,
                                  'the simulator to refuse', ignore=['simulator'])
        assert process.returncode == 2
        assert 'one clock per graph' in open(process.log_path).read()
    finally:
        processes.close()


def schema_defaults():
    from crawler_ros.core import params as schema
    return dict(schema.DEFAULTS)


def test_the_bag_tools_take_the_namespace_from_the_bag():
    from types import SimpleNamespace as Info
    from crawler_ros.bag import BagError
    from crawler_ros.bag.names import namespace_of
    string, odom = 'std_msgs/msg/String', 'nav_msgs/msg/Odometry'

    def info(*topics):
        return Info(path='b', topics=[Info(name=n, msgtype=t) for n, t in topics])
    assert namespace_of(info(('/r7/gait', string), ('/r7/odom', odom))) == '/r7'
    assert namespace_of(info(('/a/b/odom', odom))) == '/a/b'
    assert namespace_of(info(('/gait', string))) == '/'
    assert namespace_of(info(('/chatter', string))) == '/crawler'
    with pytest.raises(BagError, match=r'several crawlers \(/r1, /r2\)'):
        namespace_of(info(('/r1/gait', string), ('/r2/gait', string)))


@pytest.fixture
def ros():
    """Yield a private rclpy context and an executor on it; shut both down after the test."""
    from participants import own_participant
    with own_participant() as (context, executor):
        yield context, executor


def spin_until(executor, condition, seconds):
    """Spin until condition() holds or `seconds` pass; return condition()."""
    import time
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and not condition():
        executor.spin_once(timeout_sec=0.05)
    return condition()


def test_a_peer_that_matched_and_never_asserted_liveliness_is_gone_after_a_lease(ros):
    """A writer matched, not alive yet, is not gone within a lease of its match; then it is."""
    import copy
    import time
    import rclpy
    from rclpy.qos import LivelinessPolicy
    from crawler_ros.nodes import liveness
    from std_msgs.msg import Empty
    context, executor = ros
    peer = rclpy.create_node('simulator', namespace='/t2', context=context)
    watcher = rclpy.create_node('estimator', namespace='/t2', context=context)
    # MANUAL_BY_TOPIC satisfies the watcher's AUTOMATIC request; never published, it
    # asserts nothing: a peer killed before its first assertion reached us
    silent_qos = copy.copy(liveness.ALIVE_QOS)
    silent_qos.liveliness = LivelinessPolicy.MANUAL_BY_TOPIC
    peer.create_publisher(Empty, liveness.ALIVE_TOPIC, silent_qos)
    watch = liveness.PeerWatch(watcher, ('simulator',))
    executor.add_node(watcher)
    try:
        assert spin_until(executor, lambda: 'simulator' in watch.matched_at, 10.0)
        matched = watch.matched_at['simulator']
        assert watch.gone() == [] and not watch.alive['simulator']
        spin_until(executor, lambda: time.monotonic() > matched + liveness.LEASE + 0.5, 10.0)
        assert watch.gone() == ['/t2/simulator'] and 'simulator' not in watch.seen
    finally:
        for node in (peer, watcher):
            node.destroy_node()


def test_a_stuck_peer_misses_its_deadline_and_a_gone_one_its_lease(ros):
    """Peers by QoS events: no heartbeat but alive is silent while it lives, then gone."""
    import time
    import rclpy
    from crawler_ros.nodes import liveness
    from participants import own_participant, SpunInTurn
    context, executor = ros
    # the peer in a participant of its own, as a node in its own process (test/participants.py)
    with own_participant() as (peer_context, peer_executor):
        peer = rclpy.create_node('simulator', namespace='/t1', context=peer_context)
        watcher = rclpy.create_node('estimator', namespace='/t1', context=context)
        beat = liveness.heartbeat(peer)
        watch = liveness.PeerWatch(watcher, ('simulator',))
        peer_executor.add_node(peer)
        executor.add_node(watcher)
        both = SpunInTurn(peer_executor, executor)
        assert spin_until(both, lambda: watch.alive['simulator'], 10.0)
        spin_until(both, lambda: False, 1.0)
        assert watch.silent() == [] and watch.gone() == []
        peer.destroy_timer(beat)   # its executor stuck from now: its participant lives on
        began = time.monotonic()
        silent = ['/t1/simulator']
        assert spin_until(executor, lambda: watch.silent() == silent, 3 * liveness.LEASE)
        assert time.monotonic() - began >= 0.5 * liveness.LEASE and watch.gone() == []
        spin_until(executor, lambda: False, 2 * liveness.LEASE)   # longer than a lease
        assert watch.silent() == silent and watch.gone() == []
        peer_executor.remove_node(peer)
        peer.destroy_node()
        assert spin_until(executor, lambda: watch.gone() == ['/t1/simulator'], 3 * liveness.LEASE)
        assert watch.silent() == []
        watcher.destroy_node()


def test_a_spinning_node_freezes_what_it_made_at_start_up_out_of_the_collector(ros):
    """A full collection then traverses only what came after the start (no 30 ms stall)."""
    import gc
    import types
    from rclpy.node import Node
    from crawler_ros.nodes import spin

    class Quiet(Node):

        def wind_down(self, executor):
            pass
    node = Quiet('frozen', namespace='/t3', context=ros[0])
    before = gc.get_freeze_count()
    try:
        spin.spin_until_stopped(node, types.SimpleNamespace(requested=True))
        assert gc.get_freeze_count() > before + 1000
    finally:
        gc.unfreeze()   # this test process goes on collecting as before
        node.destroy_node()


def test_the_collectors_pauses_are_counted():
    import gc
    from crawler_ros.nodes.collector import CollectorPauses
    pauses = CollectorPauses.watch()
    assert CollectorPauses.watch() is pauses    # one per process
    before = pauses.values()
    gc.collect(0)
    gc.collect()
    after = pauses.values()
    assert after['gc_collections'] >= before['gc_collections'] + 2
    assert after['gc_full'] >= before['gc_full'] + 1
    assert after['gc_longest_ms'] > 0.0
