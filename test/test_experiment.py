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
The next experiment: within the hardware's limits and the sensor's rate, and what it gives.

Core level first (the emulator's sensor model through the estimator's tracker), then
`crawler identify` on bags written from that model, then the emulator process itself
running the suggested stroke through `crawler run --robot-odom`.
"""

import json

from crawler_ros import cli
from crawler_ros.bag import BagWriter
from crawler_ros.core import params as schema
from crawler_ros.core.comparison import identified_law
from crawler_ros.core.contract import IdentifiedLaw
from crawler_ros.core.experiment import simulated_runs, simulated_uncertainty
from crawler_ros.core.friction import Friction
from crawler_ros.core.hardware import check_limits, min_period
from crawler_ros.core.identify import normalised
from crawler_ros.core.schedule import NS, Schedule
from crawler_ros.core.sensor import measured_run, SensorModel
from messages import odometry, serialize, T
from processes import run_against_emulator

# the emulated robot's substrate: tau / mu sets a velocity scale of 0.5 m/s, within reach
LAW = Friction(3.0, 1.0, 6.0, 2.0)
TRUTH = normalised(LAW)
LIMITS = {'commands.min_length': 0.0, 'commands.max_length': 1.3, 'commands.max_rate': 1.0}
PERIODS = (0.5, 1.0, 2.0)  # three breathers of 0.1 m: peak rates 0.63, 0.31, 0.16 m/s


def emulated(law, strokes_params, cycles=3, seed=0):
    """Cycles the estimator closes on the emulator's sensor model (87 Hz +-30 %, noise)."""
    return simulated_runs(law, strokes_params, SensorModel(), cycles, seed)


def widest(law: IdentifiedLaw, name: str) -> float:
    return law.law[name].high - law.law[name].low


def inside(law: IdentifiedLaw) -> bool:
    return all(c.low <= TRUTH[n] <= c.high for n, c in law.law.items())


def test_the_next_experiment_respects_the_limits_and_the_sensor_and_keeps_its_promise():
    """Three seeds: the suggested run shrinks the widest interval; the truth stays inside."""
    ratios = []
    for seed in range(3):
        cycles, odometry = emulated(LAW, [{'gait.period': p} for p in PERIODS], seed=seed)
        before = identified_law(cycles, odometry=odometry, limits=LIMITS)
        assert before.comparison.preferred == 'bingham' and before.fitted
        following = before.next_experiment
        params = dict(schema.DEFAULTS, **{'gait.amplitude': following.amplitude,
                                          'gait.period': following.period})
        # the gait generator's own check accepts it (it refuses past a limit)
        check_limits(Schedule.of(schema.build_stroke(params), params['gait.rate']),
                     dict(params, **LIMITS))
        assert following.peak_rate <= LIMITS['commands.max_rate']
        shortest = min_period(odometry.sensor.rate, odometry.largest_gap)
        assert following.period >= shortest >= 20.0 / odometry.sensor.rate
        assert following.samples_per_cycle >= 20.0
        new, _ = emulated(LAW, [{'gait.amplitude': following.amplitude,
                                 'gait.period': following.period}],
                          cycles=following.cycles, seed=seed + 50)
        assert len(new) == following.cycles  # every cycle judged
        after = identified_law(cycles + new, model='bingham', design=False)
        name = following.coefficient
        promised = following.sd_after / following.sd_now
        obtained = widest(after, name) / widest(before, name)
        ratios.append(obtained / promised)
        print(f'seed {seed}: {following.amplitude!r} m at {following.period!r} s: '
              f'{name} interval x{obtained:.3g} (promised sd x{promised:.3g})')
        assert obtained < 1.0 and inside(after), after.law
    print('obtained / promised', [round(r, 2) for r in ratios])
    # the linearised promise is optimistic by up to about 1.6 (docs/real-robot.md)
    assert max(ratios) < 2.5


def test_a_short_stroke_is_what_the_sensor_cannot_measure():
    """The issue's 0.4 m at 0.031 s: 3 samples a cycle at 87 Hz; 0.2 m at 0.25 s: 10x noise."""
    sensor = SensorModel()
    assert min_period(sensor.rate, 2.6 / sensor.rate) > 0.031
    assert simulated_uncertainty({'gait.amplitude': 0.4, 'gait.period': 0.031}, LAW,
                                 sensor) == float('inf')
    slow = simulated_uncertainty({'gait.amplitude': 0.2, 'gait.period': 1.0}, LAW, sensor)
    fast = simulated_uncertainty({'gait.amplitude': 0.2, 'gait.period': 0.25}, LAW, sensor)
    assert fast > 10.0 * slow  # the interpolation across the boundary's kink


# -- crawler identify on bags ------------------------------------------------------------

def write_bag(path, stroke: dict, law, cycles: int, seed: int, limits=None,
              sensor=SensorModel()):
    """Write a bag as a robot's run leaves it: /crawler/gait, the odometry of `sensor`."""
    params = dict(schema.DEFAULTS, **stroke, **(limits or {}))
    schedule = Schedule.of(schema.build_stroke(params), params['gait.rate'])
    start = 10 * NS
    description = {'params': {k: v for k, v in params.items()
                              if k.split('.')[0] in ('body', 'gait') or k in (limits or {})},
                   'start_ns': start, 'first_cycle': 0, 'epoch': 0, 'cycles': cycles,
                   'schedule': schedule.describe()}
    stamps, x = measured_run(schedule, law, cycles, sensor, seed)

    with BagWriter(path) as writer:
        writer.add_topic('/crawler/gait', 'std_msgs/msg/String')
        writer.add_topic('/robot/odom', 'nav_msgs/msg/Odometry')
        writer.write('/crawler/gait', start, serialize(T['std_msgs/msg/String'](
            data=json.dumps(description))))
        for stamp, value in zip(stamps, x):
            stamp = int(stamp) + start
            writer.write('/robot/odom', stamp, serialize(odometry(stamp, float(value))))
    return path


def identify_json(capsys, *argv) -> IdentifiedLaw:
    assert cli.main(['identify', *argv, '--odom', '/robot/odom', '--json']) == 0
    return IdentifiedLaw.from_json(capsys.readouterr().out)


def test_crawler_identify_takes_the_limits_from_the_bags_and_the_command_line(tmp_path,
                                                                              capsys):
    recorded = dict(LIMITS, **{'commands.max_rate': 0.8})
    bags = [str(write_bag(tmp_path / f'b{k}', {'gait.period': p}, LAW, 3, k, recorded))
            for k, p in enumerate(PERIODS)]
    law = identify_json(capsys, *bags)
    assert law.comparison.preferred == 'bingham' and law.model == 'bingham'
    following = law.next_experiment
    assert following.limits['commands.max_rate'] == 0.8  # recorded by the gait generator
    assert following.peak_rate <= 0.8 and following.limits['odometry.rate'] > 80.0
    tighter = identify_json(capsys, *bags, '--set', 'commands.max_rate=0.4')
    assert tighter.next_experiment.limits['commands.max_rate'] == 0.4
    assert tighter.next_experiment.peak_rate <= 0.4
    assert cli.main(['identify', *bags, '--odom', '/robot/odom', '--set',
                     'gait.period=2.0']) == 2
    error = capsys.readouterr().err
    assert error.count('\n') == 1 and '--set takes a hardware limit' in error
    # the text: one line says which model, with the statistic and its threshold
    assert cli.main(['identify', *bags[:1], '--odom', '/robot/odom']) == 0
    text = capsys.readouterr().out
    print(text)
    assert 'dry and newtonian fit equally (within the noise' in text
    assert 'no stroke can tell them apart' in text


# -- the emulator process ----------------------------------------------------------------

def test_the_suggested_experiment_run_on_the_emulator_shrinks_its_interval(
        tmp_path, capsys):
    """
    Three breathers (bags from the emulator's sensor model), then the suggestion run for real.

    The emulator process on LAW with its 87 Hz +-30 % sensor, `crawler run --robot-odom`
    with the suggested stroke and the limits (the gait generator refuses a stroke past
    them), then `crawler identify` on all four bags.
    """
    bags = [str(write_bag(tmp_path / f'b{k}', {'gait.period': p}, LAW, 3, k, LIMITS))
            for k, p in enumerate(PERIODS)]
    before = identify_json(capsys, *bags)
    following = before.next_experiment
    assert following.peak_rate <= LIMITS['commands.max_rate']
    assert following.period >= following.limits['odometry.min_period']
    law = {'tau_minus': LAW.tau_minus, 'tau_plus': LAW.tau_plus, 'mu_minus': LAW.mu_minus,
           'mu_plus': LAW.mu_plus}
    settings = [f'gait.amplitude={following.amplitude!r}',
                f'gait.period={following.period!r}'] + [f'{k}={v!r}' for k, v in LIMITS.items()]
    run = run_against_emulator(
        {'seed': 5, **{k: repr(v) for k, v in law.items()}},
        ['--cycles', str(following.cycles), '--timeout', '40', '--bag',
         str(tmp_path / 'next')] + [a for s in settings for a in ('--set', s)])
    out, err = run.stdout, run.stderr
    assert run.returncode == 0, out + err
    judged = [c['cycle'] for c in json.loads(out)['cycles']]
    assert judged == list(range(1, following.cycles + 1)), err
    after = identify_json(capsys, *bags, str(tmp_path / 'next'), '--model', 'bingham')
    name = following.coefficient
    print(f'{following.amplitude!r} m at {following.period!r} s: {name} '
          f'[{before.law[name].low:.3g}, {before.law[name].high:.3g}] -> '
          f'[{after.law[name].low:.3g}, {after.law[name].high:.3g}] (promised sd x'
          f'{following.sd_after / following.sd_now:.3g})')
    assert widest(after, name) < widest(before, name)
    assert inside(after), after.law
