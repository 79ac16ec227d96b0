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
What a robot can run and measure (no ROS): its actuators' limits, its sensor's bound.

The gait generator refuses a stroke past `commands.min_length`, `commands.max_length` or
`commands.max_rate` (check_limits, nothing clipped); the experiment design
(core.experiment) searches only strokes it would accept, with periods the odometry can
judge (min_period).
"""

import math

import numpy as np

from . import params as schema
from .schedule import NS

# checked here (a commands.max_force needs the law's scale, which odometry cannot identify:
# section 3.1; not checked until the gait generator checks it)
LIMITS = ('commands.min_length', 'commands.max_length', 'commands.max_rate')
# A cycle the odometry can judge: at least this many samples at the rate seen ...
SAMPLES_PER_CYCLE = 20
# ... and a quarter period (the estimator's rule for the samples bracketing a boundary,
# core.estimation.MAX_GAP) at least this many times the longest gap seen between samples.
GAP_MARGIN = 2.0


def limits_of(params: dict) -> dict:
    """Return the hardware limits in `params` (defaults where absent), by name."""
    return {k: float(params.get(k, schema.DEFAULTS[k])) for k in LIMITS}


def check_limits(schedule, params: dict):
    """Raise ParamError naming the first limit the stroke's setpoints would exceed."""
    lengths = np.asarray(schedule.lengths, dtype=float)
    low, high = float(lengths.min()), float(lengths.max())
    if low < params['commands.min_length']:
        raise schema.ParamError(f'the stroke reaches a segment length of {low!r} m, below '
                                f'commands.min_length = {params["commands.min_length"]!r} m')
    if high > params['commands.max_length']:
        raise schema.ParamError(f'the stroke reaches a segment length of {high!r} m, above '
                                f'commands.max_length = {params["commands.max_length"]!r} m')
    fastest = peak_rate(schedule)
    if fastest > params['commands.max_rate']:
        raise schema.ParamError(f'the stroke moves a segment at {fastest!r} m/s, above '
                                f'commands.max_rate = {params["commands.max_rate"]!r} m/s')


def peak_rate(schedule) -> float:
    """Return the fastest segment length rate [m/s] of a schedule: its rates and secants."""
    lengths = np.asarray(schedule.lengths, dtype=float)
    # the setpoints move linearly between their stamps: the secant rates are commanded
    stamps = np.array([schedule.stamp_ns(j) for j in range(schedule.samples + 1)]) / NS
    following = np.roll(lengths, -1, axis=0)
    secant = np.abs(following - lengths) / np.diff(stamps)[:, None]
    return float(max(secant.max(), np.abs(schedule.rates).max()))


def min_period(rate: float, largest_gap: float) -> float:
    """
    Return the shortest period [s] whose cycles the odometry seen can judge.

    Args:
        rate: the odometry's sample rate seen [Hz].
        largest_gap: the longest interval seen between two samples [s] (drops included).

    Returns:
        max(SAMPLES_PER_CYCLE / rate, 4 GAP_MARGIN largest_gap): a boundary is judged only
        if its bracketing samples are at most T/4 apart (docs/real-robot.md).
    """
    if not (rate > 0.0 and math.isfinite(rate)):
        return 0.0
    return max(SAMPLES_PER_CYCLE / rate, 4.0 * GAP_MARGIN * max(largest_gap, 0.0))
