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

"""Seeded random design problems: a law, a body of N = 1 to 4 and its limits."""

from typing import Tuple

from crawler_ros.core.friction import Friction
from crawler_ros.design.families import Body, Limits
import numpy as np


def random_case(seed: int) -> Tuple[Body, Friction, Limits]:
    """
    Return (body, law, limits) of seed: N = 1 + seed % 4, dry, Newtonian or Bingham.

    The law's yield and viscous parts both resist less towards +x (tau_- >= tau_+,
    mu_- >= mu_+: (3.13) for each), the direction the designer moves the crawler.
    """
    rng = np.random.default_rng(1000 + seed)
    segments = 1 + seed % 4
    kind = ('bingham', 'dry', 'newtonian')[(seed // 4) % 3]
    tau = np.sort(rng.uniform(0.2, 3.0, 2))[::-1] if kind != 'newtonian' else np.zeros(2)
    mu = np.sort(rng.uniform(0.2, 3.0, 2))[::-1] if kind != 'dry' else np.zeros(2)
    law = Friction(tau[0], tau[1], mu[0], mu[1])
    share = 1.0 / segments
    low = share * rng.uniform(0.4, 0.9)
    high = share * rng.uniform(1.1, 1.8)
    return Body(segments, 1.0), law, Limits(low, high, share * rng.uniform(0.2, 2.0))
