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
Bags of real runs, and what `crawler bag replay`, `crawler bag play` and `crawler report` do.

`crawler run --cycles 3 --fast` (the installed executables, as separate processes) records a
bag in each storage; the assertions are on the bag alone: message counts, setpoint stamps
against the schedule, x1 against the core's `run_cycles` bit for bit, the recorded
/crawler/progress against the odometry, and the offline replay of the estimator. The mcap
bag is then played back into a fresh estimator process and plotted. Offline tests build
small bags in tmp_path for the replay's differences and errors.
"""

import json
import os
import signal
import subprocess
import time

from ament_index_python.packages import get_package_prefix
from crawler_ros import cli
from crawler_ros.bag import BagWriter, read_messages
from crawler_ros.bag.metadata import qos_from_dicts
from crawler_ros.core import params as schema
from crawler_ros.core.contract import GaitDescription
from crawler_ros.core.estimation import CycleTracker
from crawler_ros.core.schedule import NS, run_cycles, Schedule
from crawler_ros.core.theory import eq_3_14, predict
from messages import header, odometry, serialize, T
import numpy as np
import pytest

LIB = os.path.join(get_package_prefix('crawler_ros'), 'lib', 'crawler_ros')
CRAWLER = os.path.join(LIB, 'crawler')
CYCLES = 3
PNG_SIGNATURE = b'\x89PNG\r\n\x1a\n'
INFINITE = {'sec': 9223372036, 'nsec': 854775807}


def offered(durability: str, depth: int = 0) -> tuple:
    return qos_from_dicts([{
        'history': 'unknown' if not depth else 'keep_last', 'depth': depth,
        'reliability': 'reliable', 'durability': durability, 'deadline': INFINITE,
        'lifespan': INFINITE, 'liveliness': 'automatic',
        'liveliness_lease_duration': INFINITE, 'avoid_ros_namespace_conventions': False}])


LATCHED = offered('transient_local')


def stamp_ns(stamp) -> int:
    return stamp.sec * NS + stamp.nanosec


def progress_of(msg) -> dict:
    """Return {cycle: values} of a DiagnosticArray, with the header stamp."""
    found = {}
    for status in msg.status:
        values = {kv.key: kv.value for kv in status.values}
        values['header.stamp'] = str(stamp_ns(msg.header.stamp))
        found[int(values['cycle'])] = values
    return found


# -- a real run, recorded -----------------------------------------------------------------

@pytest.fixture(scope='module', params=['mcap', 'sqlite3'])
def recorded(request, tmp_path_factory):
    """Record `crawler run --cycles 3 --fast` into a bag; return the bag and what it holds."""
    storage = request.param
    bag = tmp_path_factory.mktemp(f'run_{storage}') / 'bag'
    scratch = tmp_path_factory.mktemp(f'tmp_{storage}')
    result = subprocess.run([CRAWLER, 'run', '--cycles', str(CYCLES), '--fast', '--json',
                             '--bag', str(bag), '--storage', storage],
                            capture_output=True, text=True, timeout=60,
                            env=dict(os.environ, TMPDIR=str(scratch)))
    assert result.returncode == 0, result.stdout + result.stderr
    # a run that went well leaves no logs behind
    assert not [p for p in scratch.iterdir() if p.name.startswith('crawler-run-')]
    streams = {}
    for topic, _, _, msg in read_messages(bag):
        streams.setdefault(topic, []).append(msg)
    return {'bag': bag, 'storage': storage, 'run': json.loads(result.stdout),
            'streams': streams}


def expected_run():
    """Return the parameters, the schedule and x1 at every setpoint, from the core alone."""
    params = schema.resolve({'gait.cycles': CYCLES})
    schedule = Schedule.of(schema.build_stroke(params), params['gait.rate'])
    return params, schedule, run_cycles(schedule, schema.build_friction(params), CYCLES)


def require_complete(recorded):
    """Fail early, and say why, where a test needs the whole run in the bag."""
    _, schedule, _ = expected_run()
    streams = recorded['streams']
    whole = CYCLES * schedule.samples + 1
    have = {t: len(streams.get(t, [])) for t in ('/crawler/gait', '/crawler/odom')}
    assert have == {'/crawler/gait': 1, '/crawler/odom': whole}, \
        f'the recorded bag is incomplete ({have}): see test_recorded_bag_holds_every_message'


def test_recorded_bag_holds_every_message(recorded):
    _, schedule, _ = expected_run()
    streams = recorded['streams']
    setpoints = CYCLES * schedule.samples + 1
    counts = {t: len(streams.get(t, [])) for t in
              ('/crawler/setpoints', '/crawler/odom', '/crawler/joint_states',
               '/crawler/gait', '/crawler/config')}
    assert counts == {'/crawler/setpoints': setpoints, '/crawler/odom': setpoints,
                      '/crawler/joint_states': setpoints, '/crawler/gait': 1,
                      '/crawler/config': 1}, f'{recorded["storage"]} bag {recorded["bag"]}'
    statuses = {}
    for msg in streams.get('/crawler/progress', []):
        statuses.update(progress_of(msg))
    assert sorted(statuses) == list(range(1, CYCLES + 1))


def test_setpoint_stamps_follow_the_schedule_without_gaps(recorded):
    require_complete(recorded)
    _, schedule, _ = expected_run()
    streams = recorded['streams']
    gait = json.loads(streams['/crawler/gait'][0].data)
    assert gait['schedule'] == schedule.describe()
    start = gait['start_ns']
    expected = [schedule.stamp_ns(k, start) for k in range(CYCLES * schedule.samples + 1)]
    for topic in ('/crawler/setpoints', '/crawler/odom', '/crawler/joint_states'):
        assert [stamp_ns(m.header.stamp) for m in streams[topic]] == expected, topic


def test_odometry_equals_the_core_bit_for_bit(recorded):
    require_complete(recorded)
    _, schedule, x = expected_run()
    odom = np.array([m.pose.pose.position.x for m in recorded['streams']['/crawler/odom']])
    assert odom.tolist() == x.tolist()
    n = schedule.samples
    assert np.diff(odom[::n]).tolist() == np.diff(x[::n]).tolist()
    assert [c['displacement'] for c in recorded['run']['cycles']] == np.diff(x[::n]).tolist()
    positions = [m.position.tolist() for m in recorded['streams']['/crawler/joint_states']]
    lengths = [schedule.sample(k)[0].tolist() for k in range(len(positions))]
    assert positions == lengths


def test_odometry_velocity_is_the_papers(recorded):
    """The simulator's velocity: the balance at each setpoint, (3.14) for the dry breather."""
    require_complete(recorded)
    params, schedule, _ = expected_run()
    alpha = schema.build_friction(params).alpha
    odom = recorded['streams']['/crawler/odom']
    stamps = [stamp_ns(m.header.stamp) for m in odom]
    lengths = [schedule.sample(k)[0].sum() for k in range(len(odom))]
    assert odom[0].twist.twist.linear.x == 0.0              # nothing integrated yet
    for k in range(1, len(odom)):
        rate = (lengths[k] - lengths[k - 1]) / ((stamps[k] - stamps[k - 1]) / NS)
        want = eq_3_14(rate, alpha)
        # a closed form against the balance at the interval's end: to 1e-12 of the rate
        assert abs(odom[k].twist.twist.linear.x - want) <= 1e-12 * abs(rate), (k, rate)
    assert max(abs(m.twist.twist.linear.x) for m in odom) > 0.0


def test_progress_agrees_with_the_odometry(recorded):
    require_complete(recorded)
    _, schedule, _ = expected_run()
    streams = recorded['streams']
    odom = [(stamp_ns(m.header.stamp), m.pose.pose.position.x) for m in streams['/crawler/odom']]
    statuses = {}
    for msg in streams['/crawler/progress']:
        statuses.update(progress_of(msg))
    n = schedule.samples
    params = schema.resolve({'gait.cycles': CYCLES})
    paper = predict(schema.build_stroke(params), schema.build_friction(params))
    assert sorted(statuses) == list(range(1, CYCLES + 1))
    for cycle, values in statuses.items():
        (t0, x0), (t1, x1) = odom[(cycle - 1) * n], odom[cycle * n]
        assert values['measured'] == repr(x1 - x0)
        assert values['t_start'] == repr(t0 / NS) and values['t_end'] == repr(t1 / NS)
        assert values['header.stamp'] == str(t1)
        measured, predicted = float(values['measured']), float(values['predicted'])
        assert values['abs_error'] == repr(abs(measured - predicted))
        # the default breather on the dry law (3, 1): (3.15), (2 alpha - 1)|delta| = 0.05 m,
        # from the paper alone; the cycle meets it to 1e-12 (docs/interfaces.md)
        assert (values['regime'], values['equation']) == (paper.regime, '(3.15)')
        assert predicted == pytest.approx(0.05, rel=1e-12, abs=0.0)
        assert measured == pytest.approx(predicted, rel=1e-12, abs=0.0)


def test_replay_is_identical(recorded, capsys):
    require_complete(recorded)
    assert cli.main(['bag', 'replay', str(recorded['bag'])]) == 0
    out = capsys.readouterr().out
    assert 'identical' in out
    assert cli.main(['bag', 'replay', '--json', str(recorded['bag'])]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result['identical'] and result['differences'] == []
    assert [c['cycle'] for c in result['cycles']] == list(range(1, CYCLES + 1))
    assert all(c['live'] == c['replayed'] for c in result['cycles'])


# -- played back into a fresh estimator ---------------------------------------------------

class Listener:
    """A /crawler/progress reader in a private rclpy context."""

    def __init__(self):
        import rclpy
        from crawler_ros.nodes.qos import PROGRESS_QOS
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        self.rclpy = rclpy
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('progress_listener', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.statuses, self.published = {}, {}
        self.node.create_subscription(DiagnosticArray, '/crawler/progress', self._on_progress,
                                      PROGRESS_QOS)

    def _on_progress(self, msg):
        for cycle, values in progress_of(msg).items():
            self.statuses[cycle] = values
            self.published[cycle] = self.published.get(cycle, 0) + 1

    def spin_until(self, condition, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while not condition() and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.05)
        return condition()

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.context)


def stop(process, timeout: float = 10.0):
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
        try:
            process.wait(timeout)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
    return process.returncode


def test_playback_into_a_fresh_estimator(recorded, tmp_path):
    if recorded['storage'] != 'mcap':
        pytest.skip('played back from the mcap bag only (time)')
    require_complete(recorded)
    recorded_statuses = {}
    for msg in recorded['streams']['/crawler/progress']:
        recorded_statuses.update(progress_of(msg))
    listener = Listener()
    log = open(tmp_path / 'estimator.log', 'w')
    # sim time: the bag's /clock is played too; the results are stamped from the odometry
    estimator = subprocess.Popen([os.path.join(LIB, 'estimator'), '--ros-args', '-p',
                                  'use_sim_time:=true'], stdout=log, stderr=subprocess.STDOUT,
                                 start_new_session=True)
    player = None
    try:
        assert listener.spin_until(
            lambda: listener.node.count_publishers('/crawler/progress') > 0, 20.0), \
            'the estimator did not come up'
        # Not /crawler/progress: only the fresh estimator's output is to be seen. Played once
        # the estimator's readers of every played topic are matched: reliable, none is lost.
        player = subprocess.Popen(
            [CRAWLER, 'bag', 'play', str(recorded['bag']), '--rate', '4.0', '--wait', '30',
             '--wait-for-subscribers', '--topics', '/crawler/config', '/crawler/gait',
             '/crawler/odom', '/clock'], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            text=True, start_new_session=True)
        # the player ends once its reliable writers were acknowledged (or 2 s after)
        done = listener.spin_until(
            lambda: len(listener.statuses) >= CYCLES and player.poll() is not None, 60.0)
        assert done, f'cycles from the fresh estimator: {sorted(listener.statuses)}'
        # a repeat has no event to wait for: a second more after every input was taken
        listener.spin_until(lambda: False, 1.0)
    finally:
        played = stop(player) if player is not None else 0
        code = stop(estimator)
        log.close()
        listener.close()
    assert played == 0, player.communicate()[0]  # it ended by itself, every message played
    assert code in (0, -signal.SIGINT), (tmp_path / 'estimator.log').read_text()
    assert sorted(listener.statuses) == sorted(recorded_statuses)
    assert set(listener.published.values()) == {1}, listener.published
    for cycle, values in recorded_statuses.items():
        again = listener.statuses[cycle]
        assert (again['measured'], again['predicted']) == (values['measured'],
                                                           values['predicted'])
        assert again == values


# -- the report ---------------------------------------------------------------------------

def test_report_writes_pngs_and_a_readme(recorded, tmp_path, capsys):
    if recorded['storage'] != 'mcap':
        pytest.skip('reported from the mcap bag only (time)')
    require_complete(recorded)
    out = tmp_path / 'report'
    assert cli.main(['report', str(recorded['bag']), '--out', str(out), '--json']) == 0
    written = json.loads(capsys.readouterr().out)
    for name in ('x1.png', 'body.png', 'cycles.png'):
        data = (out / name).read_bytes()
        assert data.startswith(PNG_SIGNATURE) and len(data) > 1000, name
        assert str(out / name) in written.values()
    readme = (out / 'README.md').read_text()
    assert 'breathing' in readme and 'τ₋' in readme
    for name in ('x1.png', 'body.png', 'cycles.png'):
        assert f']({name})' in readme
    rows = [line for line in readme.splitlines() if line.startswith('| ') and
            line.split('|')[1].strip().isdigit()]
    assert len(rows) == CYCLES
    assert 'identical' in readme
    # the default output is BAG/report
    assert cli.main(['report', str(recorded['bag'])]) == 0
    capsys.readouterr()
    assert (recorded['bag'] / 'report' / 'README.md').is_file()


# -- offline: small bags made here --------------------------------------------------------

def diagnostics(ns: int, values: dict):
    status = T['diagnostic_msgs/msg/DiagnosticStatus'](
        level=0, name='crawler/progress', message='', hardware_id='',
        values=[T['diagnostic_msgs/msg/KeyValue'](key=k, value=v) for k, v in values.items()])
    return T['diagnostic_msgs/msg/DiagnosticArray'](header=header(ns), status=[status])


def make_bag(path, cycles: int = 2, tamper=None, gait: bool = True, config=None,
             namespace: str = '/crawler', change=None):
    """
    Write a bag as a run would leave it: config, gait, odometry, progress.

    The progress is what the estimator's tracker makes of the odometry; `tamper(cycle,
    values)` may change it before it is written. The topics are under `namespace`.
    `change`: (cycle, config) a new config announced once that cycle closed, which the
    estimator follows from then on.
    """
    params = schema.resolve({'gait.rate': 20.0, 'gait.cycles': cycles})
    stroke, friction = schema.build_stroke(params), schema.build_friction(params)
    schedule = Schedule.of(stroke, params['gait.rate'])
    x = run_cycles(schedule, friction, cycles)
    description = {'params': {k: v for k, v in params.items() if k.startswith(('body', 'gait'))},
                   'start_ns': 0, 'first_cycle': 0, 'epoch': 0, 'type': stroke.kind,
                   'stroke': stroke.describe(), 'schedule': schedule.describe()}
    config = config if config is not None else {
        k: v for k, v in params.items() if k.startswith(('body', 'friction'))}
    writer = BagWriter(path).open()
    string = T['std_msgs/msg/String']
    topic = {name: f'{namespace}/{name}' for name in ('config', 'gait', 'odom', 'progress')}
    for name, msgtype in (('config', 'std_msgs/msg/String'), ('gait', 'std_msgs/msg/String'),
                          ('odom', 'nav_msgs/msg/Odometry'),
                          ('progress', 'diagnostic_msgs/msg/DiagnosticArray')):
        writer.add_topic(topic[name], msgtype, LATCHED)
    writer.write(topic['config'], 0, serialize(string(data=json.dumps(config))))
    if gait:
        writer.write(topic['gait'], 0, serialize(string(data=json.dumps(description))))
    tracker = CycleTracker()
    tracker.set_gait(GaitDescription.from_dict(description), friction)
    for k, value in enumerate(x):
        stamp = schedule.stamp_ns(k)
        writer.write(topic['odom'], stamp, serialize(odometry(stamp, float(value))))
        for result in tracker.add(stamp, float(value), friction):
            values = dict(result.to_pairs())
            if tamper is not None:
                tamper(result.cycle, values)
            writer.write(topic['progress'], stamp, serialize(diagnostics(stamp, values)))
            if change is not None and result.cycle == change[0]:
                writer.write(topic['config'], stamp + 1,
                             serialize(string(data=json.dumps(change[1]))))
                friction = schema.build_friction(dict(schema.DEFAULTS, **change[1]))
    writer.close()
    return path


def test_replay_of_a_consistent_bag_is_identical(tmp_path, capsys):
    bag = make_bag(tmp_path / 'bag')
    assert cli.main(['bag', 'replay', str(bag)]) == 0
    assert 'identical' in capsys.readouterr().out


def test_identify_and_replay_take_the_same_cycles_from_a_bag_whose_config_changes(
        tmp_path, capsys):
    from crawler_ros.bag.reestimate import reestimate
    from crawler_ros.bag.feed import bag_observations
    config = {'body.length': 1.0, 'body.segments': 1, 'friction.tau_minus': 3.0,
              'friction.tau_plus': 1.0}
    bag = make_bag(tmp_path / 'bag', cycles=4, config=config,
                   change=(2, dict(config, **{'friction.tau_minus': 5.0})))
    live = {}
    for _, _, _, msg in read_messages(bag, ['/crawler/progress']):
        live.update(progress_of(msg))
    # the live estimator followed the change: cycles 3 and 4 have the new prediction
    alpha_before, alpha_after = 3.0 / 4.0, 5.0 / 6.0
    amplitude = schema.DEFAULTS['gait.amplitude']
    # (3.15) before and after the change: closed forms, to rounding
    assert [float(live[c]['predicted']) for c in (1, 2, 3, 4)] == pytest.approx(
        [(2 * alpha_before - 1) * amplitude] * 2 + [(2 * alpha_after - 1) * amplitude] * 2,
        rel=1e-12, abs=0.0)
    outcome = reestimate(bag)
    assert outcome.identical, outcome.differences    # the replay followed it too
    found, configured, _ = bag_observations(bag)
    assert configured.tau_minus == 3.0               # the first config: the one configured
    assert [o['cycle'] for o in found] == sorted(outcome.replayed) == [1, 2, 3, 4]
    assert [repr(o['measured']) for o in found] == [
        outcome.replayed[c]['measured'] for c in (1, 2, 3, 4)]
    assert cli.main(['bag', 'replay', str(bag)]) == 0
    capsys.readouterr()
    assert cli.main(['identify', '--json', str(bag)]) == 0
    assert json.loads(capsys.readouterr().out)['cycles'] == 4


def test_replay_prints_where_it_differs(tmp_path, capsys):
    def tamper(cycle, values):
        if cycle == 2:
            values['measured'] = repr(float(np.nextafter(float(values['measured']), 1.0)))

    bag = make_bag(tmp_path / 'bag', tamper=tamper)
    live = {}
    for _, _, _, msg in read_messages(bag, ['/crawler/progress']):
        live.update(progress_of(msg))
    assert cli.main(['bag', 'replay', str(bag)]) == 1
    out = capsys.readouterr().out
    assert 'DIFFERENT: 1 value(s)' in out
    line = next(line for line in out.splitlines() if line.startswith('2 '))
    assert line.split()[1:3] == ['measured', live[2]['measured']]
    assert cli.main(['bag', 'replay', '--json', str(bag)]) == 1
    result = json.loads(capsys.readouterr().out)
    assert not result['identical']
    [difference] = result['differences']
    assert difference['cycle'] == 2 and difference['key'] == 'measured'
    assert difference['live'] == live[2]['measured'] != difference['replayed']


def test_replay_reports_missing_and_extra_cycles(tmp_path, capsys):
    def tamper(cycle, values):
        if cycle == 1:
            values['cycle'] = '7'

    bag = make_bag(tmp_path / 'bag', tamper=tamper)
    assert cli.main(['bag', 'replay', '--json', str(bag)]) == 1
    result = json.loads(capsys.readouterr().out)
    assert [(d['cycle'], d['key'], d['live'], d['replayed']) for d in result['differences']] \
        == [(1, '(cycle)', None, 'replayed'), (7, '(cycle)', 'published', None)]


def test_replay_of_a_bad_bag_exits_2(tmp_path, capsys):
    assert cli.main(['bag', 'replay', str(tmp_path / 'missing')]) == 2
    assert 'no such bag' in capsys.readouterr().err
    bag = make_bag(tmp_path / 'nogait', gait=False)
    assert cli.main(['bag', 'replay', str(bag)]) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and '/crawler/gait has no message' in err


def test_report_of_a_small_bag_without_joint_states(tmp_path, capsys):
    bag = make_bag(tmp_path / 'bag', config={'body.length': 1.0, 'body.segments': 1,
                                             'friction.tau_minus': 3.0,
                                             'friction.tau_plus': 1.0,
                                             'estimator.tolerance': 0.05})
    assert cli.main(['report', str(bag)]) == 0
    capsys.readouterr()
    out = bag / 'report'
    for name in ('x1.png', 'body.png', 'cycles.png'):
        assert (out / name).read_bytes().startswith(PNG_SIGNATURE)
    readme = (out / 'README.md').read_text()
    assert 'tolerance 0.05' in readme and 'identical' in readme


def test_report_of_a_namespaced_bag_names_its_own_topics(tmp_path, capsys):
    bag = make_bag(tmp_path / 'bag', namespace='/r7')
    assert cli.main(['report', str(bag)]) == 0
    capsys.readouterr()
    readme = (bag / 'report' / 'README.md').read_text()
    assert '/r7/progress, recorded live' in readme and 'identical' in readme
    assert '/crawler/' not in readme


# -- the writer: a topic's offered QoS learnt after its first messages ---------------------

@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_messages_written_before_the_offered_qos_was_known_are_read(tmp_path, storage):
    # The recorder subscribes to the crawler's topics before their publishers exist and
    # replaces the offered QoS once it sees them; splits closed before that must still read.
    clock = [0.0]
    writer = BagWriter(tmp_path / 'bag', storage, clock=lambda: clock[0]).open()
    writer.add_topic('/crawler/gait', 'std_msgs/msg/String', offered('transient_local', 1))
    string = T['std_msgs/msg/String']
    writer.write('/crawler/gait', 1, serialize(string(data='first')))
    clock[0] = 2.0
    writer.tick()  # the first split is closed with the provisional QoS
    writer.set_offered_qos('/crawler/gait', LATCHED)
    writer.write('/crawler/gait', 2, serialize(string(data='second')))
    writer.close()
    assert [m.data for _, _, _, m in read_messages(tmp_path / 'bag')] == ['first', 'second']


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
@pytest.mark.parametrize('finished', [False, True])
def test_an_interrupted_split_rotation_keeps_the_split(tmp_path, storage, finished):
    # A SIGINT can land inside the closing of a file (a BagWriter used without the
    # recorder's stop flag): sqlite3 closes one a second, MCAP at its max_bag_duration.
    clock = [0.0]
    writer = BagWriter(tmp_path / 'bag', storage, clock=lambda: clock[0],
                       max_bag_duration=1).open()
    writer.add_topic('/crawler/gait', 'std_msgs/msg/String', LATCHED)
    string = T['std_msgs/msg/String']
    for i in range(100):
        writer.write('/crawler/gait', i, serialize(string(data=str(i))))
    split = writer._split
    close = split.file.close

    def interrupted(custom_data):
        if finished:
            close(custom_data)
        raise KeyboardInterrupt

    split.file.close = interrupted
    clock[0] = 2.0
    with pytest.raises(KeyboardInterrupt):
        if storage == 'sqlite3':
            writer.tick()
        else:
            writer.write('/crawler/gait', 2_000_000_000, serialize(string(data='late')))
    split.file.close = close
    writer.close()
    assert [m.data for _, _, _, m in read_messages(tmp_path / 'bag')] == [
        str(i) for i in range(100)]
