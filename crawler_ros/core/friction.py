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

"""The directional Bingham-type friction law of the paper, eq. (2.1)."""

from dataclasses import dataclass
import math
from typing import Dict, NamedTuple

import numpy as np

from .arrays import FloatOrArray


class Law(NamedTuple):
    """The four numbers of (2.1) as the kernel takes them: tau [N/m], mu [N s/m^2]."""

    tau_minus: float
    tau_plus: float
    mu_minus: float
    mu_plus: float

    @property
    def free_side(self) -> int:
        """+1: no resistance to motion towards +x; -1: none towards -x; 0: both resist."""
        if self.tau_plus == self.mu_plus == 0.0:
            return 1
        return -1 if self.tau_minus == self.mu_minus == 0.0 else 0


@dataclass(frozen=True)
class Friction:
    """
    Force per unit current length f(v), eq. (2.1).

    f = tau_minus - mu_minus v for v < 0, f in [-tau_plus, tau_minus] at v = 0,
    f = -tau_plus - mu_plus v for v > 0. All four are >= 0 and not all zero
    (footnote 1). No orientation (3.13) is assumed here.
    """

    tau_minus: float
    tau_plus: float
    mu_minus: float = 0.0
    mu_plus: float = 0.0

    def __post_init__(self):
        values = (self.tau_minus, self.tau_plus, self.mu_minus, self.mu_plus)
        names = ('tau_minus', 'tau_plus', 'mu_minus', 'mu_plus')
        for name, value in zip(names, values):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f'friction.{name} must be a number, got {value!r}')
            if not math.isfinite(value) or value < 0.0:
                raise ValueError(f'friction.{name} must be finite and >= 0, got {value!r}')
        if not any(values):
            raise ValueError('friction: tau_minus, tau_plus, mu_minus, mu_plus are all zero '
                             '(no interaction with the substrate, footnote 1)')
        for name, value in zip(names, values):
            object.__setattr__(self, name, float(value))

    @property
    def law(self) -> Law:
        """(tau_minus, tau_plus, mu_minus, mu_plus), the kernel's order."""
        return Law(self.tau_minus, self.tau_plus, self.mu_minus, self.mu_plus)

    def force(self, v: FloatOrArray) -> FloatOrArray:
        """Single-valued part of f(v) [N/m] at v [m/s]; nan at v = 0 (f is [-tau_+, tau_-])."""
        v = np.asarray(v, dtype=float)
        out = np.where(v < 0.0, self.tau_minus - self.mu_minus * v,
                       -self.tau_plus - self.mu_plus * v)
        return np.where(v == 0.0, np.nan, out)

    def mirrored(self) -> 'Friction':
        """Return the law seen in the mirrored axis x -> -x: minus and plus swap."""
        return Friction(self.tau_plus, self.tau_minus, self.mu_plus, self.mu_minus)

    def scaled(self, factor: float) -> 'Friction':
        """Return the law times a positive factor (the motion does not change)."""
        if not factor > 0.0:
            raise ValueError(f'scale factor must be > 0, got {factor!r}')
        return Friction(self.tau_minus * factor, self.tau_plus * factor,
                        self.mu_minus * factor, self.mu_plus * factor)

    @property
    def is_dry(self) -> bool:
        """Whether the law is dry: mu_- = mu_+ = 0 (section 3.1)."""
        return self.mu_minus == 0.0 and self.mu_plus == 0.0

    @property
    def is_newtonian(self) -> bool:
        """Whether the law is Newtonian: tau_- = tau_+ = 0 (section 3.1)."""
        return self.tau_minus == 0.0 and self.tau_plus == 0.0

    @property
    def alpha(self) -> float:
        """Return alpha = tau_- / (tau_- + tau_+), section 3.1 (dry friction); nan if undefined."""
        total = self.tau_minus + self.tau_plus
        return self.tau_minus / total if total > 0.0 else math.nan

    @property
    def beta(self) -> float:
        """Return beta = sqrt(mu_- / mu_+), section 3.1 (Newtonian friction); inf if mu_+ = 0."""
        if self.mu_plus == 0.0:
            return math.inf if self.mu_minus > 0.0 else math.nan
        return math.sqrt(self.mu_minus / self.mu_plus)

    def is_oriented(self) -> bool:
        """Orientation assumption (3.13): +x is the direction of least resistance."""
        if self.mu_minus != self.mu_plus:
            return self.mu_minus > self.mu_plus
        return self.tau_minus >= self.tau_plus

    def as_dict(self) -> Dict[str, float]:
        """Return the four coefficients by name: tau [N/m], mu [N s/m^2]."""
        return {'tau_minus': self.tau_minus, 'tau_plus': self.tau_plus,
                'mu_minus': self.mu_minus, 'mu_plus': self.mu_plus}
