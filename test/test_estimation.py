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

"""Cycle accounting from odometry, without ROS: epochs, duplicates, restarts."""

from crawler_ros.core import params as schema
from crawler_ros.core.estimation import CycleTracker
from crawler_ros.core.friction import Friction
from crawler_ros.core.schedule import run_cycles, Schedule
import pytest

LAW = Friction(3.0, 1.0)


def gait(params, start_ns=0, first_cycle=0, epoch=0):
    schedule = Schedule.of(schema.build_stroke(params), params['gait.rate'])
    return schedule, {'params': params, 'start_ns': start_ns, 'first_cycle': first_cycle,
                      'epoch': epoch, 'schedule': schedule.describe()}


def feed(tracker, schedule, x, start_ns=0, offset=0.0, indices=None):
    results = []
    for k in (range(len(x)) if indices is None else indices):
        results += tracker.add(schedule.stamp_ns(k, start_ns), x[k] + offset, LAW)
    return results


def test_cycles_are_reported_once_in_order_even_with_odometry_first():
    params = dict(schema.DEFAULTS, **{'gait.rate': 20.0})
    schedule, description = gait(params)
    x = run_cycles(schedule, LAW, 3)
    tracker = CycleTracker()
    early = feed(tracker, schedule, x, indices=range(5))  # before the gait is known
    assert early == []
    results = tracker.set_gait(description, LAW)
    results += feed(tracker, schedule, x, indices=range(5, len(x)))
    results += feed(tracker, schedule, x)  # duplicates: nothing new
    assert [r['cycle'] for r in results] == [1, 2, 3]
    assert all(r['measured'] == pytest.approx(0.05, rel=1e-12) for r in results)
    assert all(r['equation'] == '(3.15)' for r in results)


def test_a_restarted_simulator_does_not_close_a_cycle_across_the_restart():
    params = dict(schema.DEFAULTS, **{'gait.rate': 20.0})
    schedule, description = gait(params)
    x = run_cycles(schedule, LAW, 4)
    tracker = CycleTracker()
    tracker.set_gait(description, LAW)
    n = schedule.samples
    first = feed(tracker, schedule, x, indices=range(0, n + 5))
    # the new simulator replays the history from setpoint 3 with its own origin
    replay = feed(tracker, schedule, x - x[3], indices=range(3, len(x)))
    assert [r['cycle'] for r in first] == [1]
    assert tracker.resyncs == 1
    assert [r['cycle'] for r in replay] == [2, 3, 4]
    assert all(r['measured'] == pytest.approx(0.05, rel=1e-12) for r in first + replay)


def test_a_new_epoch_closes_the_old_cycle_and_opens_its_own():
    params = dict(schema.DEFAULTS, **{'gait.rate': 20.0})
    schedule, description = gait(params)
    bigger = dict(params, **{'gait.amplitude': 0.2})
    tracker = CycleTracker()
    tracker.set_gait(description, LAW)
    x_old = run_cycles(schedule, LAW, 2)
    results = feed(tracker, schedule, x_old)
    switch = schedule.stamp_ns(2 * schedule.samples)
    new_schedule, new_description = gait(bigger, start_ns=switch, first_cycle=2, epoch=1)
    results += tracker.set_gait(new_description, LAW)
    x_new = run_cycles(new_schedule, LAW, 2) + x_old[-1]
    results += feed(tracker, new_schedule, x_new, start_ns=switch)
    assert [r['cycle'] for r in results] == [1, 2, 3, 4]
    assert [round(r['measured'], 12) for r in results] == [0.05, 0.05, 0.1, 0.1]
    assert [r['predicted'] for r in results] == pytest.approx([0.05, 0.05, 0.1, 0.1])


def test_a_restarted_generator_numbers_its_cycles_on():
    friction = Friction(3.0, 1.0)
    stroke = schema.build_stroke(schema.resolve({}))
    schedule = Schedule.of(stroke, 10.0)
    tracker = CycleTracker()

    def gait(run, start_ns):
        return {'params': {}, 'start_ns': start_ns, 'first_cycle': 0, 'epoch': 0,
                'run': run, 'schedule': schedule.describe()}
    period = schedule.period_ns
    tracker.set_gait(gait('first', 0), friction)
    numbers = [r['cycle'] for k in range(3)
               for r in tracker.add(k * period, 0.05 * k, friction)]
    assert numbers == [1, 2]
    # killed mid-cycle 3; the new run starts later and counts its epochs from 0 again
    tracker.set_gait(gait('second', 10 * period), friction)
    numbers = [r['cycle'] for k in range(10, 13)
               for r in tracker.add(k * period, 0.05 * k, friction)]
    assert numbers == [3, 4]
