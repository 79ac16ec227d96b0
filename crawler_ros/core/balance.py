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
The exact force balance (2.6) of an N-segment affine crawler: u = x1dot from the rates.

The computation is kernel.solve (the same code that integrates intervals); this module
adapts arguments and keeps `force_bounds`, an independent, slow, stable evaluation of F
that the tests use as the oracle of every balance.
"""

import threading

from typing import Tuple

import numpy as np
import numpy.typing as npt

from . import kernel
from .friction import Friction, Law

SMALL = kernel.SMALL


def single_velocity(rate: float, law: Law) -> float:
    """Return u [m/s] for one segment at length rate `rate` [m/s]: the breather (3.2)."""
    return kernel.single_velocity(float(rate), *law)


def solve_velocity(lengths: npt.ArrayLike, rates: npt.ArrayLike, friction: Friction) -> float:
    """
    Return the left-end velocity u = x1dot [m/s] with 0 in F(u) (2.6).

    lengths: (N,) [m] > 0; rates: (N,) [m/s]. Where a side of the law is frictionless
    the zero set of F is a half-line; the velocity then is its finite end.
    """
    lengths = kernel.array(lengths)
    rates = kernel.array(rates)
    floats, ints = _scratch(len(rates))
    return kernel.solve(lengths, rates, friction.tau_minus, friction.tau_plus,
                        friction.mu_minus, friction.mu_plus, floats, ints)


def _scratch(count: int):
    """
    Return the kernel's scratch for `count` segments, kept per thread between calls.

    Fresh arrays of 10^4 elements come from pages the allocator has just given back, and
    faulting them in costs as much as the balance; the kernel writes every row it reads.
    Two arrays, not the workspace's eleven rows: each argument costs numba a type check.
    """
    space = getattr(_LOCAL, 'space', None)
    if space is not None and space[0].shape[1] >= count:
        return space
    space = (np.empty((9, max(count, 1))), np.empty((2, max(count, 1)), dtype=np.intp))
    if count <= _KEEP:
        _LOCAL.space = space
    return space


_LOCAL = threading.local()
_KEEP = 1 << 17     # larger bodies allocate afresh rather than pin ten rows of them


def force_bounds(lengths: npt.ArrayLike, rates: npt.ArrayLike, friction: Friction,
                 u: float) -> Tuple[float, float]:
    """(F(u+), F(u-)) [N], summed segment by segment in a stable form: 0 in F(u) iff lo<=0<=hi."""
    lengths = np.asarray(lengths, dtype=float)
    offsets = np.concatenate([[0.0], np.cumsum(np.asarray(rates, dtype=float))])
    v_low = u + np.minimum(offsets[:-1], offsets[1:])
    v_high = u + np.maximum(offsets[:-1], offsets[1:])
    tm, tp, mm, mp = friction.law
    width = v_high - v_low
    negative = np.clip(np.where(width > 0.0, -v_low / np.where(width > 0, width, 1.0), 0.0),
                       0.0, 1.0)
    mean_neg = tm - mm * 0.5 * (np.minimum(v_low, 0.0) + np.minimum(v_high, 0.0))
    mean_pos = -tp - mp * 0.5 * (np.maximum(v_low, 0.0) + np.maximum(v_high, 0.0))
    phi = negative * mean_neg + (1.0 - negative) * mean_pos
    rigid_low = (width == 0.0) & (v_low < 0.0)
    phi = np.where(rigid_low, mean_neg, phi)
    at_rest = (width == 0.0) & (v_low == 0.0)
    upper = np.where(at_rest, tm, phi)
    lower = np.where(at_rest, -tp, phi)
    return float(lengths @ lower), float(lengths @ upper)
