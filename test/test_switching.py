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

"""Live stroke changes: checked before anything is sent, at a cycle boundary, a transition."""

import json

from crawler_ros.core import hardware
from crawler_ros.core import params as schema
from crawler_ros.core import transition as path
from crawler_ros.core.contract import GaitDescription
from crawler_ros.core.friction import Friction
from crawler_ros.core.metrics import evaluate
from crawler_ros.core.schedule import cycle_displacements, NS, Schedule
from crawler_ros.nodes.estimator import Estimator
from crawler_ros.nodes.gait_generator import GaitGenerator
from crawler_ros.nodes.simulator import Simulator
from messages import setpoint_path
import numpy as np
import pytest
import rclpy
from rclpy.parameter import Parameter
from std_srvs.srv import SetBool

LIMITS = {'commands.min_length': 0.8, 'commands.max_length': 1.2, 'commands.max_rate': 0.5}
# a loop whose first shape (0.9 m) is not the breather's (L = 1 m): a transition first
LOOP = {'gait.type': 'loop', 'gait.vertices': [0.9, 1.1], 'gait.leg_durations': [0.5, 1.5],
        'gait.period': 2.0}


def overrides(values: dict) -> list:
    return [Parameter(name, value=value) for name, value in values.items()]


def params_of(**values) -> dict:
    return schema.resolve(dict(LIMITS, **values))


def test_transition_is_straight_on_whole_nanoseconds_and_within_the_rate():
    rng = np.random.default_rng(3)
    for _ in range(500):
        start, end = rng.uniform(0.8, 1.2, 3), rng.uniform(0.8, 1.2, 3)
        max_rate, rate = rng.uniform(0.01, 2.0), rng.uniform(10.0, 1000.0)
        params = params_of(**{'commands.max_rate': max_rate, 'gait.rate': rate})
        found = path.plan(start, end, np.zeros(3), params)
        stamps, lengths, _ = found.path()
        assert all(isinstance(s, int) for s in stamps) and stamps[0] == 0
        assert np.array_equal(lengths[0], start) and np.array_equal(lengths[-1], end)
        # on the straight line at its own stamp, no farther apart than 1/gait.rate
        fractions = np.array(stamps) / found.period_ns
        assert lengths == pytest.approx(start + fractions[:, None] * (end - start), abs=1e-12)
        assert max(np.diff(stamps)) <= NS / rate + 1
        fastest = hardware.path_rate(stamps, lengths, found.rates)
        assert fastest <= max_rate
        # the shortest such path: one nanosecond less would pass the limit's margin
        assert np.abs(end - start).max() * NS / (found.period_ns - 1) > max_rate * (
            1 - path.RATE_MARGIN) or found.period_ns <= round(NS / rate)
        hardware.check_path(stamps, lengths, params, 'the transition', found.rates)
    assert path.plan([1.0], [1.0], [0.0], params_of()) is None


def test_max_force_is_checked_against_the_configured_law():
    # a dry one-segment breather: the part at rest splits l so that tau_plus a = tau_minus b
    # (a + b = l), and N at the split is tau_minus tau_plus / (tau_minus + tau_plus) l, at
    # most 3/4 (L + delta) = 0.825 N on tau_minus 3, tau_plus 1 N/m
    law = {'friction.tau_minus': 3.0, 'friction.tau_plus': 1.0}
    stroke = schema.build_stroke(params_of(**law))
    peak = float(evaluate([stroke], Friction(3.0, 1.0, 0.0, 0.0), 200.0).peak_force[0])
    assert peak == pytest.approx(0.825, rel=1e-9)
    hardware.check_stroke(params_of(**law, **{'commands.max_force': 0.826}))
    with pytest.raises(schema.ParamError) as refused:
        hardware.check_stroke(params_of(**law, **{'commands.max_force': 0.824}))
    text = str(refused.value)
    assert '\n' not in text and 'commands.max_force' in text and 'tau_minus 3.0' in text
    # a law twice as strong doubles the force (rate independent, (2.1))
    with pytest.raises(schema.ParamError):
        hardware.check_stroke(params_of(**{'friction.tau_minus': 6.0, 'friction.tau_plus': 2.0,
                                           'commands.max_force': 1.6}))
    hardware.check_stroke(params_of(**{'friction.tau_minus': 6.0, 'friction.tau_plus': 2.0,
                                       'commands.max_force': 1.651}))


def test_switch_runs_a_transition_at_the_boundary_within_the_limits(ros, listening):
    context, add, spin_until = ros
    cycles = 100  # more than the fast-mode window: the change lands mid-run
    fast = overrides(dict(LIMITS, **{'sim.fast': True, 'gait.cycles': cycles,
                                     'gait.rate': 50.0, 'gait.amplitude': 0.1}))
    add(Simulator(context=context, parameter_overrides=fast))
    add(Estimator(context=context))
    with listening(context) as inbox:
        _switch(context, add, spin_until, inbox, fast, cycles)


def _switch(context, add, spin_until, inbox, fast, cycles: int):
    gen = add(GaitGenerator(context=context, parameter_overrides=fast))
    assert spin_until(lambda: len(inbox['progress']) >= 1)
    # refused: past max_rate; nothing changes, and the reason is one line
    too_fast = dict(LOOP, **{'gait.leg_durations': [0.1, 1.9]})
    result = gen.set_parameters_atomically([Parameter(k, value=v) for k, v in too_fast.items()])
    assert not result.successful and 'commands.max_rate' in result.reason
    assert '\n' not in result.reason
    assert gen.get_parameter('gait.type').value == 'breathing'
    result = gen.set_parameters_atomically([Parameter(k, value=v) for k, v in LOOP.items()])
    assert result.successful, result.reason
    assert spin_until(lambda: len(inbox['progress']) >= cycles, timeout=60.0)
    rows = [{kv.key: kv.value for kv in m.status[0].values} for m in inbox['progress']]
    assert [int(r['cycle']) for r in rows] == list(range(1, cycles + 1))
    announced = [GaitDescription.from_json(m.data) for m in inbox['gait']]
    assert [g.epoch for g in announced] == [0, 2]
    old, new = announced
    lead = new.transition
    assert lead is not None and lead.epoch == 1 and lead.end_ns == new.start_ns
    switch = new.first_cycle
    assert lead.start_ns == old.start_ns + switch * old.period_ns  # at a cycle boundary
    assert lead.start == (1.0,) and lead.end == (0.9,)
    # 0.1 m at 0.5 m/s (less its margin): 0.2 s, rounded up to the nanosecond
    assert lead.schedule.period_ns == 200_000_201
    # the estimator judges the cycles of both strokes, not the transition
    loop = schema.build_stroke(params_of(**LOOP))
    exact = cycle_displacements(Schedule.of(loop, 50.0), Friction(3.0, 1.0, 0.0, 0.0), 1)[0]
    measured = [float(r['measured']) for r in rows]
    assert measured[:switch] == pytest.approx([0.05] * switch, rel=1e-9)  # (3.15)
    assert measured[switch:] == pytest.approx([exact] * (cycles - switch), rel=1e-9)
    # every setpoint sent (this listener takes one per spin: let it catch up): within the
    # limits, the secants too, no jump anywhere
    count = switch * 50 + len(lead.schedule.offsets_ns) + (cycles - switch) * 100 + 1
    assert spin_until(lambda: len(inbox['setpoints']) >= count, timeout=30.0)
    stamps, lengths = setpoint_path(inbox['setpoints'])
    assert len(stamps) == count == gen.published
    assert np.all(np.diff(stamps) > 0)
    assert lengths.min() >= 0.8 and lengths.max() <= 1.2
    assert hardware.path_rate(stamps, lengths) <= 0.5
    inside = (stamps >= lead.start_ns) & (stamps <= lead.end_ns)
    assert list(stamps[inside] - lead.start_ns) == list(lead.schedule.offsets_ns) + [
        lead.schedule.period_ns]


def test_a_designed_stroke_at_max_rate_passes_the_check(ros):
    from crawler_ros.design import Body, design, LawSet, Limits
    context, add, spin_until = ros
    found = design(Body(1, 1.0, 50.0), LawSet(Friction(3.0, 1.0, 0.0, 0.0)),
                   Limits(0.8, 1.2, 0.5), 'speed', family='loop', restarts=1, baseline=False)
    assert found.margins['commands.max_rate'] < 1e-5  # at the limit, to its margin
    gen = add(GaitGenerator(context=context, parameter_overrides=overrides(
        dict(LIMITS, **{'gait.rate': 50.0}))))
    result = gen.set_parameters_atomically([Parameter(k, value=v)
                                            for k, v in found.gait.items()])
    assert result.successful, result.reason
    assert json.loads(json.dumps(found.gait))['gait.type'] == gen.get_parameter(
        'gait.type').value


def test_a_transition_travels_on_the_gait_description():
    stroke = schema.build_stroke(params_of(**LOOP))
    schedule = Schedule.of(stroke, 200.0)
    found = path.plan([1.0], schedule.sample(0)[0], schedule.sample(0)[1], params_of())
    document = {'start_ns': 5 * NS + found.period_ns, 'epoch': 2, 'schedule': schedule.describe(),
                'transition': {'epoch': 1, 'start_ns': 5 * NS, 'from': [1.0], 'to': [0.9],
                               'schedule': {'period_ns': found.period_ns,
                                            'offsets_ns': list(found.offsets_ns)}}}
    description = GaitDescription.from_dict(document)
    assert description.begin_ns == 5 * NS and description.transition.end == (0.9,)
    assert GaitDescription.from_json(description.to_json()) == description
    for key, value, words in (('start_ns', 6 * NS, 'its period_ns must be start_ns'),
                              ('from', [1.0, 1.0], 'as many lengths'),
                              ('to', [-0.9], 'transition.to must hold lengths > 0')):
        broken = json.loads(json.dumps(document))
        (broken if key == 'start_ns' else broken['transition'])[key] = value
        with pytest.raises(ValueError, match=words):
            GaitDescription.from_dict(broken)


def test_bag_check_expects_the_transition_stamps():
    from crawler_ros.bag.completeness import Timeline
    breather = Schedule.of(schema.build_stroke(params_of()), 200.0)
    loop = Schedule.of(schema.build_stroke(params_of(**LOOP)), 200.0)
    found = path.plan([1.0], loop.sample(0)[0], loop.sample(0)[1], params_of())
    boundary = 3 * breather.period_ns
    lead = {'epoch': 1, 'start_ns': boundary, 'from': [1.0], 'to': [0.9],
            'schedule': {'period_ns': found.period_ns, 'offsets_ns': list(found.offsets_ns)}}
    timeline = Timeline()
    for document in ({'start_ns': 0, 'epoch': 0, 'schedule': breather.describe()},
                     # announced twice for one boundary: the second replaces the first
                     {'start_ns': boundary, 'epoch': 1, 'schedule': breather.describe()},
                     {'start_ns': boundary + found.period_ns, 'epoch': 2,
                      'schedule': loop.describe(), 'transition': lead}):
        timeline.add_gait(GaitDescription.from_dict(document))
    sent = ([breather.stamp_ns(k) for k in range(3 * breather.samples)]
            + [boundary + o for o in found.offsets_ns]
            + [loop.stamp_ns(k, boundary + found.period_ns) for k in range(2 * loop.samples)])
    assert all(timeline.on_schedule(t) for t in sent)
    # the breather's stamps after the boundary are no longer scheduled
    assert not timeline.on_schedule(boundary + breather.offsets_ns[1])
    count, first, last = timeline.between(None, sent[-1] + 1)
    assert (count, first, last) == (len(sent), 0, sent[-1])


def test_pause_holds_the_shape_at_a_boundary_and_resume_takes_a_change(ros, listening):
    context, add, spin_until = ros
    cycles = 100
    fast = overrides(dict(LIMITS, **{'sim.fast': True, 'gait.cycles': cycles,
                                     'gait.rate': 50.0, 'gait.amplitude': 0.1}))
    sim = add(Simulator(context=context, parameter_overrides=fast))
    add(Estimator(context=context))
    with listening(context) as inbox:
        gen = add(GaitGenerator(context=context, parameter_overrides=fast))
        caller = add(rclpy.create_node('caller', context=context))
        pause = caller.create_client(SetBool, '/crawler/gait_generator/pause')

        def call(data: bool):
            future = pause.call_async(SetBool.Request(data=data))
            assert spin_until(future.done)
            return future.result()
        assert pause.wait_for_service(timeout_sec=5.0)
        assert spin_until(lambda: len(inbox['progress']) >= 1)
        answer = call(True)
        assert answer.success and 'pausing at the cycle boundary' in answer.message
        assert spin_until(lambda: gen.held_ns is not None)
        held = gen.held_ns
        sent = gen.published
        # paused: nothing more goes out, and the last setpoint is the boundary's shape
        spin_until(lambda: False, timeout=1.0)
        assert gen.published == sent
        assert spin_until(lambda: len(inbox['setpoints']) == sent)
        stamps, lengths = setpoint_path(inbox['setpoints'])
        assert stamps[-1] == held and held % NS == 0 and list(lengths[-1]) == [1.0]
        assert spin_until(lambda: sim.stamp_ns == held)
        assert GaitDescription.from_json(inbox['gait'][-1].data).held_ns == held
        # a change while paused is checked now, and runs (through its transition) on resume
        result = gen.set_parameters_atomically([Parameter(k, value=v) for k, v in LOOP.items()])
        assert result.successful, result.reason
        assert gen.published == sent
        answer = call(False)
        assert answer.success and 'resumed' in answer.message
        assert spin_until(lambda: gen.finished, timeout=60.0)
        assert spin_until(lambda: len(inbox['progress']) >= cycles, timeout=60.0)
    rows = [{kv.key: kv.value for kv in m.status[0].values} for m in inbox['progress']]
    assert [int(r['cycle']) for r in rows] == list(range(1, cycles + 1))
    switch = held // NS
    loop = schema.build_stroke(params_of(**LOOP))
    exact = cycle_displacements(Schedule.of(loop, 50.0), Friction(3.0, 1.0, 0.0, 0.0), 1)[0]
    measured = [float(r['measured']) for r in rows]
    assert measured[:switch] == pytest.approx([0.05] * switch, rel=1e-9)
    assert measured[switch:] == pytest.approx([exact] * (cycles - switch), rel=1e-9)
    announced = [GaitDescription.from_json(m.data) for m in inbox['gait']]
    assert [g.epoch for g in announced] == [0, 1, 3]
    lead = announced[-1].transition
    assert lead.start_ns == held + NS // 50 and lead.start == (1.0,) and lead.end == (0.9,)
    stamps, lengths = setpoint_path(inbox['setpoints'])
    assert lengths.min() >= 0.8 and lengths.max() <= 1.2
    assert hardware.path_rate(stamps, lengths) <= 0.5


def test_a_robot_switching_strokes_is_recorded_and_replays_across_the_transition(
        ros, listening, tmp_path):
    """Real time, the emulated robot on a law unlike the configured one; a bag of it all."""
    from crawler_ros.bag.info import bag_info
    from crawler_ros.bag.reader import read_messages
    from crawler_ros.bag.reestimate import reestimate
    from crawler_ros.nodes.emulator import Emulator
    from crawler_ros.nodes.recorder import Recorder
    context, add, spin_until = ros
    bag = tmp_path / 'bag'
    recorder = add(Recorder(context=context, parameter_overrides=overrides(
        {'recorder.output': str(bag), 'recorder.topics': '/robot/odom'})))
    remap = ['--ros-args', '-r', 'odom:=/robot/odom']
    limits = overrides(LIMITS)
    estimator = add(Estimator(context=context, cli_args=remap))
    add(Emulator(context=context, cli_args=remap, parameter_overrides=limits + overrides(
        {'emulator.tau_minus': 2.0, 'emulator.tau_plus': 1.0, 'emulator.seed': 5})))
    with listening(context) as inbox:
        assert spin_until(lambda: estimator.best_effort is not None
                          and len(estimator.measured) > 10)
        assert spin_until(lambda: '/robot/odom' in recorder.recording)
        spin_until(lambda: False, timeout=0.3)
        gen = add(GaitGenerator(context=context, parameter_overrides=limits + overrides(
            {'gait.rate': 100.0, 'gait.cycles': 4, 'gait.wait_readers': 2})))
        assert spin_until(lambda: len(inbox['progress']) >= 1, timeout=20.0)
        result = gen.set_parameters_atomically([Parameter(k, value=v) for k, v in LOOP.items()])
        assert result.successful, result.reason
        assert spin_until(lambda: len(inbox['progress']) >= 4, timeout=30.0)
        assert spin_until(lambda: recorder.writer.counts.get('/crawler/progress', 0) >= 4)
        spin_until(lambda: False, timeout=0.3)
        recorder.close()
    announced = [GaitDescription.from_json(m.data) for m in inbox['gait']]
    assert [g.epoch for g in announced] == [0, 2] and announced[1].transition is not None
    # the bag: both epochs, the transition's stamps on the schedule, every setpoint in limits
    info = bag_info(bag)
    assert info['complete'], info
    setpoints = [m for _, _, _, m in read_messages(bag, ['/crawler/setpoints'])]
    stamps, lengths = setpoint_path(setpoints)
    assert len(setpoints) == gen.published
    assert lengths.min() >= 0.8 and lengths.max() <= 1.2
    assert hardware.path_rate(stamps, lengths) <= 0.5
    described = [GaitDescription.from_json(m.data)
                 for _, _, _, m in read_messages(bag, ['/crawler/gait'])]
    assert [g.epoch for g in described] == [0, 2]
    # the estimator re-run offline across the transition: the same cycles, to the last digit
    outcome = reestimate(bag, '/robot/odom')
    assert sorted(outcome.replayed) == [1, 2, 3, 4] and outcome.identical, outcome.differences
