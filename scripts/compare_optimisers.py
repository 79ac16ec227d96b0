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
CMA-ES with restarts (the designer's) against scipy's differential evolution.

The same problems (a family's cube, the same batch score, one call per population), the
same budgets: the best value each reaches after a number of evaluations, and the time.
docs/design.md quotes a run. Usage: python scripts/compare_optimisers.py [--json]
"""

import argparse
import json
import time

from crawler_ros.core.friction import Friction
from crawler_ros.design import Body, families as fam, LawSet, Limits
from crawler_ros.design import designer, search
import numpy as np
from scipy import optimize

PROBLEMS = [
    ('loop, N = 1, Bingham (3, 1, 1, 4), R = 10', 'loop', Body(1, 1.0),
     Friction(3.0, 1.0, 1.0, 4.0), Limits(0.5, 1.5, 10.0)),
    ('loop, N = 2, dry (3, 1)', 'loop', Body(2, 1.0), Friction(3.0, 1.0),
     Limits(0.3, 0.7, 0.5)),
    ('loop, N = 4, Bingham (2, 1, 1, 0.5)', 'loop', Body(4, 1.0),
     Friction(2.0, 1.0, 1.0, 0.5), Limits(0.125, 0.375, 0.25)),
    ('composite_stride, dry (1.5, 1)', 'composite_stride', Body(2, 1.0),
     Friction(1.5, 1.0), Limits(0.3, 0.7, 0.5)),
    ('square_wave, N = 8, Bingham (1, 0.5, 2, 0.7)', 'square_wave', Body(8, 1.0),
     Friction(1.0, 0.5, 2.0, 0.7), Limits(0.0625, 0.1875, 0.125)),
]
SEEDS = (0, 1, 2)


class Counted:
    """The designer's score of a family, counting evaluations and the best so far."""

    def __init__(self, family, body, law, limits):
        self.family, self.body, self.limits = family, body, limits
        self.laws = np.array([law.law])
        self.count, self.best, self.trace = 0, -np.inf, []

    def __call__(self, points):
        values = designer._score(self.family, np.atleast_2d(points), self.body, self.limits,
                                 self.laws, 'speed')
        for value in values:
            self.count += 1
            self.best = max(self.best, value)
            self.trace.append(self.best)
        return values


def run_cma(problem, seed):
    _, name, body, law, limits = problem
    score = Counted(fam.REGISTRY[name], body, law, limits)
    began = time.perf_counter()
    search.maximise(score, score.family.dimension(body), seed,
                    budget=score.family.budget * score.family.dimension(body))
    return score, time.perf_counter() - began


def run_de(problem, seed, budget):
    _, name, body, law, limits = problem
    score = Counted(fam.REGISTRY[name], body, law, limits)
    d = score.family.dimension(body)

    def minus(x):    # vectorized: x is (d, S), one batch call per population
        values = score(np.asarray(x).T)
        return np.where(np.isfinite(values), -values, 1e9)
    began = time.perf_counter()
    popsize = 15
    optimize.differential_evolution(minus, [(0.0, 1.0)] * d, seed=seed, vectorized=True,
                                    updating='deferred', popsize=popsize, tol=1e-12,
                                    maxiter=max(1, budget // (popsize * d)), polish=False)
    return score, time.perf_counter() - began


def at(trace, count):
    return trace[min(count, len(trace)) - 1] if trace else -np.inf


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--json', action='store_true')
    args = parser.parse_args()
    rows = []
    for problem in PROBLEMS:
        for seed in SEEDS:
            cma, cma_s = run_cma(problem, seed)
            de, de_s = run_de(problem, seed, cma.count)
            checkpoints = [c for c in (500, 2000, 8000, cma.count) if c <= cma.count]
            rows.append({'problem': problem[0], 'seed': seed, 'evaluations': cma.count,
                         'cma': {str(c): at(cma.trace, c) for c in checkpoints},
                         'de': {str(c): at(de.trace, c) for c in checkpoints},
                         'cma_seconds': round(cma_s, 2), 'de_seconds': round(de_s, 2),
                         'de_evaluations': de.count})
            row = rows[-1]
            print(f"{problem[0]:<46} seed {seed}: CMA-ES {row['cma'][str(cma.count)]:.8g} "
                  f"({cma.count} ev, {cma_s:.1f} s)  DE {row['de'][str(cma.count)]:.8g} "
                  f"({de.count} ev, {de_s:.1f} s)", flush=True)
    if args.json:
        print(json.dumps(rows, indent=2))


if __name__ == '__main__':
    main()
