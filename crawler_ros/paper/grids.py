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

"""Parameter grids of `crawler paper`: the full report and the coarser --quick one."""

from dataclasses import dataclass

import numpy as np


def _signed(magnitudes) -> tuple:
    """Return -m and +m for every magnitude, sorted (epsilon grids on both sides of 0)."""
    values = np.asarray(magnitudes, dtype=float)
    return tuple(float(v) for v in np.sort(np.concatenate([-values, values])))


@dataclass(frozen=True)
class Grids:
    """How fine each item is sampled and how many segments its square waves have."""

    quick: bool
    table1_rates: int           # ldot values on the plotted range
    breathing_deltas: int       # delta values per law
    stride_points: int          # h values and alpha (beta) values per map
    fig6_eps: tuple
    fig6_segments: int
    fig7_eps: tuple
    fig7_segments: int          # N; Richardson uses N and 2N
    regime_eps: tuple
    regime_deltas: tuple
    regime_segments: int
    convergence_segments: tuple
    errata_segments: int        # N of the errata's square waves (and 2N)
    errata_points: int          # points per swept parameter in the errata


def grids(quick: bool) -> Grids:
    """Return the grids of the quick or the full report."""
    if quick:
        return Grids(
            quick=True, table1_rates=13, breathing_deltas=9, stride_points=8,
            fig6_eps=_signed([0.1, 0.3, 0.5, 0.7, 0.9]), fig6_segments=200,
            fig7_eps=_signed([0.1, 0.5, 0.9]) + (-0.99,), fig7_segments=40,
            regime_eps=_signed([0.15, 0.45, 0.8]),
            regime_deltas=tuple(np.linspace(0.1, 0.9, 5)), regime_segments=40,
            convergence_segments=(12, 24, 48, 96), errata_segments=40, errata_points=6)
    return Grids(
        quick=False, table1_rates=25, breathing_deltas=30, stride_points=16,
        fig6_eps=_signed([0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95]),
        fig6_segments=1600,
        fig7_eps=_signed(np.round(np.arange(0.05, 1.0, 0.1), 2)) + (-0.99,),
        fig7_segments=200,
        regime_eps=_signed(np.round(np.linspace(0.1, 0.9, 7), 3)),
        regime_deltas=tuple(np.round(np.linspace(0.05, 0.95, 13), 3)), regime_segments=100,
        convergence_segments=(25, 50, 100, 200, 400), errata_segments=200, errata_points=14)
