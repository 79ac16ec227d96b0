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
Exact time integration of x1 over one interval of linearly moving lengths.

Between two setpoints every length moves linearly, so the rates are constant; the
kernel splits the interval where the root of F enters or leaves a breakpoint and
integrates each part exactly (a stick, a constant velocity) or by Gauss-Legendre to
1e-14 relative (kernel.py). A single interval is a batch of one row (batch.step), so the
simulator node, `crawler simulate` and the batch get the same bits. The result depends
only on the arguments (no state between calls).
"""

import numpy as np
import numpy.typing as npt

from . import kernel
from .friction import Friction


def integrate_interval(start_lengths: npt.ArrayLike, end_lengths: npt.ArrayLike, duration: float,
                       friction: Friction) -> float:
    """
    Displacement [m] of the left end x1 while the lengths move linearly over `duration`.

    start_lengths, end_lengths: (N,) [m] > 0; duration [s] > 0.
    """
    start = kernel.array(start_lengths).reshape(1, -1)
    end = kernel.array(end_lengths).reshape(1, -1)
    out = np.empty(1)
    kernel.integrate_rows(start, end, np.array([float(duration)]),
                          np.array([friction.law]), out)
    return float(out[0])


def general_interval(start_lengths: npt.ArrayLike, rates: npt.ArrayLike, duration: float,
                     friction: Friction) -> float:
    """Return the event-split integral [m], without the constant-velocity shortcuts."""
    return float(kernel.split(kernel.array(start_lengths), kernel.array(rates), float(duration),
                              np.array(friction.law)))
