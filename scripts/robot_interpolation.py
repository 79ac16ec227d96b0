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
Per-cycle error of the estimator on sensor-like odometry (docs/real-robot.md).

Breathing, delta 0.1 m, T 1 s, alpha 0.75 (0.05 m per cycle), a sensor at 10, 50, 87, 200 Hz with
+-30 % jitter, without and with 1e-4 m noise (2 % drops): 20 seeds x 4 cycles each. Prints the
largest and RMS error against the exact displacement, the mean stated uncertainty (1 sigma) and
the RMS of error / uncertainty. Run: . ./env.sh && python scripts/robot_interpolation.py
"""

from crawler_ros.core import params as schema
from crawler_ros.core.contract import GaitDescription
from crawler_ros.core.estimation import CycleTracker
from crawler_ros.core.friction import Friction
from crawler_ros.core.schedule import cycle_displacements, Schedule
from crawler_ros.core.sensor import measured_run, SensorModel
import numpy as np

LAW = Friction(3.0, 1.0)


def main():
    params = dict(schema.DEFAULTS, **{'gait.rate': 200.0})
    schedule = Schedule.of(schema.build_stroke(params), 200.0)
    description = GaitDescription.from_dict({'params': params, 'start_ns': 0,
                                             'schedule': schedule.describe()})
    exact = cycle_displacements(schedule, LAW, 1)[0]
    print('rate [Hz]  noise [m]  cycles  max|err| [m]  rms err [m]  mean u [m]  rms(err/u)')
    for rate in (10.0, 50.0, 87.0, 200.0):
        for noise in (0.0, 1e-4):
            errors, bounds = [], []
            for seed in range(20):
                sensor = SensorModel(rate=rate, noise=noise, drop=0.02 if noise else 0.0)
                stamps, x = measured_run(schedule, LAW, 4, sensor, seed)
                tracker = CycleTracker()
                tracker.set_gait(description, LAW)
                for stamp, value in zip(stamps, x):
                    for result in tracker.add(int(stamp), float(value), LAW):
                        errors.append(result.measured - exact)
                        bounds.append(-1.0 if result.uncertainty is None else result.uncertainty)
            errors, bounds = np.array(errors), np.array(bounds)
            known = bounds > 0.0  # too few samples before the first boundary: unknown (-1)
            z = np.sqrt(np.mean((errors[known] / bounds[known]) ** 2))
            print(f'{rate:9.0f}  {noise:9.0e}  {len(errors):6d}  {np.abs(errors).max():12.3g}  '
                  f'{np.sqrt(np.mean(errors ** 2)):11.3g}  {bounds[known].mean():10.3g}  '
                  f'{z:10.3g}')


if __name__ == '__main__':
    main()
