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

"""Run a stroke through the exact integrator, cycle by cycle (no ROS)."""

import numpy as np

from .friction import Friction
from .integrate import integrate_samples


def samples_per_cycle(stroke, rate: float) -> int:
    """Count the setpoint intervals in one period (grid plus kinks)."""
    return len(stroke.sample_times(rate, 1)) - 1


def sampled_run(stroke, friction: Friction, rate: float, cycles: int = 1):
    """Sample times, lengths (K, N) and x1 at every sample over `cycles` periods."""
    times = stroke.sample_times(rate, cycles)
    lengths = stroke.lengths(times)
    return times, lengths, integrate_samples(times, lengths, friction)


def cycle_displacements(stroke, friction: Friction, rate: float,
                        cycles: int = 1) -> np.ndarray:
    """Displacement of x1 in each cycle; cycle boundaries are samples by construction."""
    _, _, x = sampled_run(stroke, friction, rate, cycles)
    per_cycle = samples_per_cycle(stroke, rate)
    return np.diff(x[::per_cycle])
