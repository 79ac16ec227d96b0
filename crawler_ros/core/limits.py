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
The hardware's limits on a stroke's setpoints: commands.min_length, max_length, max_rate.

The setpoints move linearly between their stamps, so what the hardware is commanded is the
sampled lengths and the secant rates between them (and the stroke's own rates at the
samples). One check for the gait generator (nothing is sent past a limit) and the designer
(nothing is designed past one); `slack` says how far inside each limit a schedule stays.
"""

import numpy as np

from .params import ParamError
from .schedule import NS

LIMITS = ('commands.min_length', 'commands.max_length', 'commands.max_rate')
# a limit at or beyond this is the default: no limit (docs/interfaces.md)
NO_LIMIT = 1.0e9


def extremes(schedule) -> dict:
    """Return the shortest and longest length [m] and the fastest rate [m/s] commanded."""
    lengths = np.asarray(schedule.lengths, dtype=float)
    stamps = np.array([schedule.stamp_ns(j) for j in range(schedule.samples + 1)]) / NS
    following = np.roll(lengths, -1, axis=0)
    secant = np.abs(following - lengths) / np.diff(stamps)[:, None]
    return {'min_length': float(lengths.min()), 'max_length': float(lengths.max()),
            'max_rate': float(max(secant.max(), np.abs(schedule.rates).max()))}


def check(schedule, params: dict) -> None:
    """Raise ParamError naming the first limit the stroke's setpoints would exceed."""
    found = extremes(schedule)
    low, high, fastest = found['min_length'], found['max_length'], found['max_rate']
    if low < params['commands.min_length']:
        raise ParamError(f'the stroke reaches a segment length of {low!r} m, below '
                         f'commands.min_length = {params["commands.min_length"]!r} m')
    if high > params['commands.max_length']:
        raise ParamError(f'the stroke reaches a segment length of {high!r} m, above '
                         f'commands.max_length = {params["commands.max_length"]!r} m')
    if fastest > params['commands.max_rate']:
        raise ParamError(f'the stroke moves a segment at {fastest!r} m/s, above '
                         f'commands.max_rate = {params["commands.max_rate"]!r} m/s')


def slack(schedule, params: dict) -> dict:
    """Return how far inside each limit the setpoints stay (< 0: past it), in its unit."""
    found = extremes(schedule)
    return {'commands.min_length': found['min_length'] - params['commands.min_length'],
            'commands.max_length': params['commands.max_length'] - found['max_length'],
            'commands.max_rate': params['commands.max_rate'] - found['max_rate']}
