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
Oracles that share no code with the kernel, for the tests of the simulated motion.

Table 1 (theory.table1_velocity, the closed form) over the schedule's own history is the
exact displacement of a breather (its segments scale together, (3.2)) and of a
constant-length crawler (sec. 3.2: its first segment), for any law; the mirror x -> -x
(the law mirrored, the segments reversed) must give the mirrored motion, for any stroke.
"""

import math

from crawler_ros.core import theory as th
from crawler_ros.core.schedule import sampled_run, Schedule
from crawler_ros.core.strokes import Stroke
import numpy as np


def table1_over_schedule(stroke, friction, rate: float, segment: int = None) -> float:
    """
    Return Table 1 over the history the simulator integrates: the schedule's lengths and ns.

    segment=None: the whole body (a breather); segment=0: the first segment (a
    constant-length crawler). The stamps are whole nanoseconds, so on a rate-dependent
    (Bingham) law this, not the continuous-time stroke, is what the simulator must equal.
    """
    start, end, durations = Schedule.of(stroke, rate).intervals
    if segment is None:
        change = end.sum(axis=1) - start.sum(axis=1)
    else:
        change = end[:, segment] - start[:, segment]
    return math.fsum(th.table1_velocity(change / durations, friction) * durations)


class Reversed(Stroke):
    """A stroke with its segments in the opposite order: x -> -x, a wave travels back."""

    def __init__(self, stroke):
        self.inner, self.kind = stroke, stroke.kind
        self.period, self.n_segments = stroke.period, stroke.n_segments

    def _lengths(self, t):
        return self.inner.lengths(t)[..., ::-1]

    def _rates(self, t):
        return self.inner.rates(t)[..., ::-1]

    def kinks(self):
        return self.inner.kinks()


def assert_mirrored(stroke, friction, rate: float, rel: float, cycles: int = 1):
    """
    Assert that the mirrored body moves the mirrored way, at every setpoint; return x1.

    The mirrored left end is -x2 = -(x1 + l - l(0)); |x1| is at most the path's length in
    shape space, so the two agree to rel of it. The motion must not be nil (0 = 0 holds).
    """
    _, lengths, x = sampled_run(stroke, friction, rate, cycles)
    _, mirrored_lengths, x_mirror = sampled_run(Reversed(stroke), friction.mirrored(), rate,
                                                cycles)
    assert np.array_equal(mirrored_lengths, lengths[:, ::-1])
    right_end = x + lengths.sum(axis=1) - lengths[0].sum()
    path = np.abs(np.diff(lengths, axis=0)).sum()
    assert np.allclose(x_mirror, -right_end, rtol=0.0, atol=rel * path)
    assert abs(x[-1]) > 1e-6 * path, 'no motion: the mirror would hold for anything'
    return x
