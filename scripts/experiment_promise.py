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
How optimistic the next experiment's linearised promise is (docs/real-robot.md).

A Bingham robot (tau 3 : 1, mu 6 : 2) measured by the emulator's sensor model (87 Hz +-30 %,
noise 1e-4 m, 2 % drops) through the estimator's tracker: three breathers of 0.1 m at 0.5, 1
and 2 s, 3 cycles each; the suggestion within commands.max_rate 1 m/s and max_length 1.3 m is
run (its cycles, another seed) and everything refitted. Per seed: the widest coefficient's
interval after / before against the promised sd_after / sd_now, and whether the truth is
inside every interval. Run: . ./env.sh && python scripts/experiment_promise.py [SEEDS]
"""

import sys

from crawler_ros.core.comparison import identified_law
from crawler_ros.core.experiment import simulated_runs
from crawler_ros.core.friction import Friction
from crawler_ros.core.identify import normalised
from crawler_ros.core.sensor import SensorModel
import numpy as np

LAW = Friction(3.0, 1.0, 6.0, 2.0)
LIMITS = {'commands.min_length': 0.0, 'commands.max_length': 1.3, 'commands.max_rate': 1.0}


def main(seeds: int = 10):
    truth, sensor, ratios, held = normalised(LAW), SensorModel(), [], 0
    print('seed  stroke              coefficient  obtained  promised  obtained/promised  inside')
    for seed in range(seeds):
        cycles, odometry = simulated_runs(LAW, [{'gait.period': p} for p in (0.5, 1.0, 2.0)],
                                          sensor, 3, seed)
        before = identified_law(cycles, odometry=odometry, limits=LIMITS)
        following = before.next_experiment
        new, _ = simulated_runs(LAW, [{'gait.amplitude': following.amplitude,
                                       'gait.period': following.period}], sensor,
                                following.cycles, seed + 1000)
        after = identified_law(cycles + new, model=before.model, design=False)
        name = following.coefficient
        obtained = ((after.law[name].high - after.law[name].low)
                    / (before.law[name].high - before.law[name].low))
        promised = following.sd_after / following.sd_now
        inside = all(c.low <= truth[n] <= c.high for n, c in after.law.items())
        ratios.append(obtained / promised)
        held += inside
        print(f'{seed:4d}  {following.amplitude:.3g} m at {following.period:.4g} s  {name:11s}  '
              f'{obtained:8.3f}  {promised:8.3f}  {obtained / promised:17.2f}  {inside}')
    print(f'obtained / promised: median {np.median(ratios):.2f}, range {min(ratios):.2f} to '
          f'{max(ratios):.2f}; truth inside after in {held} of {seeds}')


if __name__ == '__main__':
    main(*(int(a) for a in sys.argv[1:]))
