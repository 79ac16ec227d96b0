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

import dataclasses

from crawler_ros.core import params as schema
from crawler_ros.core.contract import GaitDescription
from crawler_ros.core.estimation import CycleTracker
from crawler_ros.core.friction import Friction
from crawler_ros.core.schedule import NS, run_cycles, Schedule
import pytest

LAW = Friction(3.0, 1.0)


def gait(params, start_ns=0, first_cycle=0, epoch=0):
    schedule = Schedule.of(schema.build_stroke(params), params['gait.rate'])
    return schedule, GaitDescription.from_dict({
        'params': params, 'start_ns': start_ns, 'first_cycle': first_cycle, 'epoch': epoch,
        'schedule': schedule.describe()})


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
    assert [r.cycle for r in results] == [1, 2, 3]
    # the boundaries are samples: x is taken there, (3.15) exactly (docs/interfaces.md: 1e-12)
    assert all(r.measured == pytest.approx(0.05, rel=1e-12, abs=0.0) for r in results)
    assert all(r.equation == '(3.15)' for r in results)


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
    assert [r.cycle for r in first] == [1]
    assert tracker.resyncs == 1
    assert [r.cycle for r in replay] == [2, 3, 4]
    # (3.15), exactly
    assert all(r.measured == pytest.approx(0.05, rel=1e-12, abs=0.0) for r in first + replay)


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
    assert [r.cycle for r in results] == [1, 2, 3, 4]
    assert [round(r.measured, 12) for r in results] == [0.05, 0.05, 0.1, 0.1]
    # (3.15) at delta = 0.1, 0.2: the closed form, to rounding
    assert [r.predicted for r in results] == pytest.approx([0.05, 0.05, 0.1, 0.1], rel=1e-12,
                                                           abs=0.0)


def test_a_restarted_generator_numbers_its_cycles_on():
    friction = Friction(3.0, 1.0)
    stroke = schema.build_stroke(schema.resolve({}))
    schedule = Schedule.of(stroke, 10.0)
    tracker = CycleTracker()

    def gait(run, start_ns):
        return GaitDescription.from_dict({'params': {}, 'start_ns': start_ns, 'first_cycle': 0,
                                          'epoch': 0, 'run': run,
                                          'schedule': schedule.describe()})
    period = schedule.period_ns
    tracker.set_gait(gait('first', 0), friction)
    numbers = [r.cycle for k in range(3)
               for r in tracker.add(k * period, 0.05 * k, friction)]
    assert numbers == [1, 2]
    # killed mid-cycle 3; the new run starts later and counts its epochs from 0 again
    tracker.set_gait(gait('second', 10 * period), friction)
    numbers = [r.cycle for k in range(10, 13)
               for r in tracker.add(k * period, 0.05 * k, friction)]
    assert numbers == [3, 4]


def measured(rate, noise, cycles=3, seed=0, point=0.0, drop=0.0):
    from crawler_ros.core.sensor import measured_run, SensorModel
    params = dict(schema.DEFAULTS, **{'gait.rate': 50.0})
    schedule, description = gait(params)
    sensor = SensorModel(rate=rate, noise=noise, drop=drop, point=point)
    stamps, x = measured_run(schedule, LAW, cycles, sensor, seed)
    tracker = CycleTracker()
    tracker.set_gait(description, LAW)
    results = []
    for stamp, value in zip(stamps, x):
        results += tracker.add(int(stamp), float(value), LAW)
    return tracker, results


def test_jittered_noisy_odometry_closes_every_cycle_within_its_uncertainty():
    exact = 0.05  # (3.15): (2 alpha - 1) delta
    errors, bounds = [], []
    for seed in range(6):
        tracker, results = measured(87.0, 1e-4, seed=seed, drop=0.02)
        assert [r.cycle for r in results] == [1, 2, 3]
        errors += [r.measured - exact for r in results]
        bounds += [r.uncertainty for r in results]
    assert all(0.0 < u < 1e-3 for u in bounds)
    # at the noise level: 1e-4 per sample, interpolated at both ends
    assert max(abs(e) for e in errors) < 6e-4
    assert sum(abs(e) <= 2.0 * u for e, u in zip(errors, bounds)) >= 0.8 * len(errors)
    summary = tracker.summary(0.01)
    assert summary.n == 3 and summary.agrees
    assert summary.mean == pytest.approx(exact, abs=5e-4)   # within the worst error above


def test_any_material_point_gives_the_same_displacement_per_cycle():
    _, left = measured(200.0, 0.0)
    _, middle = measured(200.0, 0.0, point=0.5)
    _, right = measured(200.0, 0.0, point=1.0)
    assert len(left) == len(middle) == len(right) == 3
    for a, b, c in zip(left, middle, right):
        for other in (b, c):  # the same within the interpolation's stated uncertainty
            bound = 3.0 * (a.uncertainty + other.uncertainty)
            assert abs(other.measured - a.measured) <= bound < 3e-4


def test_what_stops_cycles_from_closing_is_named():
    params = dict(schema.DEFAULTS, **{'gait.rate': 20.0})
    schedule, description = gait(params)
    tracker = CycleTracker()
    tracker.add(1, 0.0, LAW)
    assert tracker.obstacle == 'no gait known'
    tracker.set_gait(dataclasses.replace(description, start_ns=10 * schedule.period_ns), LAW)
    tracker.add(NS, 0.0, LAW)
    assert tracker.obstacle.startswith('stamps outside the schedule')
    tracker.add(NS - 1000, 0.0, LAW)  # overtaken on the way: dropped, not a restart
    assert tracker.reordered == 1 and tracker.resyncs == 0
    tracker.add(1, 0.0, LAW)
    assert tracker.obstacle == 'time going back'
    period = schedule.period_ns
    for k in range(9, 14):  # one sample per period: no boundary is bracketed closely
        tracker.add(k * period + period // 2, 0.0, LAW)
    assert tracker.obstacle.startswith('too few samples')
    assert tracker.reported == set()


def test_a_finished_gait_is_not_a_schedule_to_close_cycles_on():
    params = dict(schema.DEFAULTS, **{'gait.rate': 20.0, 'gait.cycles': 2})
    schedule, description = gait(params)
    x = run_cycles(schedule, LAW, 4)
    tracker = CycleTracker()
    tracker.set_gait(description, LAW)
    results = feed(tracker, schedule, x)
    assert [r.cycle for r in results] == [1, 2]
    assert tracker.obstacle.startswith('stamps outside the schedule (after')
