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
CMA-ES with restarts over a family's unit cube (pycma, ask and tell).

Each generation is one population, evaluated in one batch call (evaluate.evaluate); a
restart doubles the population (IPOP-CMA-ES, Auger and Hansen 2005), the usual remedy for
a multi-modal objective, which stick and slip make this one. Points that build no stroke
score worse than every stroke.
"""

from dataclasses import dataclass, field
import time
from typing import Any, Callable, Optional, Tuple

import cma
import numpy as np

# Restarts of a family's search, each with twice the population of the one before.
RESTARTS = 3
# Evaluations a restart may spend, per dimension of the cube.
BUDGET_PER_DIMENSION = 150
# pycma's tolerances on the objective, relative to the first population's values.
TOLERANCE = 1e-10


def cube(genomes: np.ndarray) -> np.ndarray:
    """Fold pycma's unbounded genomes into [0, 1]: (1 - cos(pi x)) / 2, smooth and onto."""
    return 0.5 - 0.5 * np.cos(np.pi * genomes)


@dataclass
class Best:
    """The best point a search found: its cube point, its value, and the cost."""

    z: Optional[np.ndarray] = None
    value: float = -np.inf
    evaluations: int = 0
    history: list = field(default_factory=list)    # (evaluations, best value) per generation


def maximise(score: Callable, dimension: int, seed: int, progress: Callable = None,
             restarts: int = RESTARTS, budget: Optional[int] = None,
             start: Optional[np.ndarray] = None) -> Best:
    """
    Maximise score over [0, 1]^dimension with IPOP-CMA-ES.

    Args:
        score: takes points (P, dimension), returns their values (P,): -inf where a point
            builds no stroke.
        dimension: of the cube.
        seed: pycma's seed is this plus one (its 0 means the clock).
        progress: called with (restart, best value, evaluations) after each restart.
        restarts: how many runs, each with twice the population of the last.
        budget: evaluations per run (default BUDGET_PER_DIMENSION per dimension).
        start: a point of the cube the first run starts from (else a random one).

    Returns the best point over every run.
    """
    best = Best()
    rng = np.random.default_rng(seed)
    budget = budget or BUDGET_PER_DIMENSION * dimension
    popsize = 4 + int(3 * np.log(dimension))
    scale = None
    if start is not None:
        best.z, best.value, best.evaluations = np.array(start), float(score([start])[0]), 1
    for restart in range(restarts):
        # unbounded for pycma, folded into the cube here (cube(), one call per population)
        options = {'popsize': popsize, 'maxfevals': budget, 'seed': seed * 1000 + restart + 1,
                   'verbose': -9, 'tolflatfitness': 20, 'tolx': 1e-9, 'tolfun': TOLERANCE,
                   'tolfunhist': TOLERANCE}
        x0 = rng.uniform(0.2, 0.8, dimension)
        if start is not None and restart == 0:
            x0 = np.arccos(1.0 - 2.0 * np.clip(start, 0.0, 1.0)) / np.pi    # cube() inverted
        es = cma.CMAEvolutionStrategy(x0, 0.3, options)
        while not es.stop():
            genomes = es.ask()
            points = cube(np.array(genomes))
            values = np.asarray(score(points), dtype=float)
            finite = np.isfinite(values)
            if scale is None and finite.any():
                # the values in units of the first ones: pycma's tolerances become relative
                scale = max(float(np.abs(values[finite]).max()), 1e-300)
            worst = values[finite].min() if finite.any() else 0.0
            # a point with no stroke ranks below every stroke (pycma minimises)
            fitness = np.where(finite, -values, -worst + 1.0 + abs(worst)) / (scale or 1.0)
            es.tell(genomes, fitness.tolist())
            best.evaluations += len(points)
            k = int(np.argmax(values))
            if values[k] > best.value:
                best.z, best.value = points[k], float(values[k])
            best.history.append((best.evaluations, best.value))
        if progress is not None:
            progress(restart, best.value, best.evaluations)
        popsize *= 2
    return best


def timed(function: Callable[..., Any], *args: Any, **kwargs: Any) -> Tuple[Any, float]:
    """Return (function(*args, **kwargs), its wall time [s])."""
    began = time.perf_counter()
    result = function(*args, **kwargs)
    return result, time.perf_counter() - began
