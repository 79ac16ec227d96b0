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
A perturbed core for `make mutate` (scripts/mutate.py), and only for it.

Python imports `sitecustomize` from its path at start-up; scripts/mutate.py puts this
directory first on PYTHONPATH for the test runs it starts, so the pytest process and every
process it spawns with its environment (`crawler` verbs, the nodes, the emulator) import
this file. Nothing in the package reads CRAWLER_MUTATION: without this directory on the
path it has no effect. CRAWLER_MUTATION=KIND:SCALE multiplies what the installed core
returns by (1 + SCALE), once each module is imported:

- displacement: kernel.integrate_rows and kernel.split (every interval integrated: the
  simulator, `crawler simulate`, the batch, run_cycles, integrate_interval);
- velocity: kernel.solve, kernel.solve_rows and balance.single_velocity (the balance
  solve: solve_velocity, batch.velocities, the simulator's odometry velocity);
- identified: identify.fit_of's coefficients and their intervals (identify.fit and
  comparison.identified_law: `crawler identify`, the estimator's /crawler/identified);
- cycle_identified: estimation.breather_ratios' alpha and beta of one cycle ((3.15), (3.17)
  inverted; the estimator's progress rows).

CRAWLER_MUTATION_LOG names a file to which each process appends one line per module it
perturbed (pid, program, module), so the runner can say which processes were reached.
"""

import importlib.abc
import os
import sys


def _parse(text: str):
    kind, _, scale = text.partition(':')
    return kind, 1.0 + float(scale or 0.0)


KIND, FACTOR = _parse(os.environ.get('CRAWLER_MUTATION', ''))


def _log(module: str) -> None:
    path = os.environ.get('CRAWLER_MUTATION_LOG')
    if path:
        with open(path, 'a') as stream:
            stream.write(f'{os.getpid()} {os.path.basename(sys.argv[0] or "-")} {module}\n')


def _scaled_out(function):
    """Wrap a kernel entry that writes its rows into its last argument, `out`."""
    def mutated(*args):
        function(*args)
        args[-1][...] *= FACTOR
    return mutated


def _scaled(function):
    def mutated(*args, **kwargs):
        return function(*args, **kwargs) * FACTOR
    return mutated


def _kernel(kernel) -> None:
    # jit.py puts the numba dispatchers into the kernel's globals at the first call of any
    # kernel function; do that now, so that the wrappers below are never overwritten. The
    # entries wrapped are called from Python only (no compiled function refers to them).
    from crawler_ros.core import jit
    with jit._LOCK:
        if any(lazy.compiled is None for lazy in jit._PENDING):
            jit._compile_all()
    if KIND == 'displacement':
        kernel.integrate_rows = _scaled_out(kernel.integrate_rows)
        kernel.split = _scaled(kernel.split)
    elif KIND == 'velocity':
        kernel.solve = _scaled(kernel.solve)
        kernel.solve_rows = _scaled_out(kernel.solve_rows)
    else:
        return
    _log('kernel')


def _balance(balance) -> None:
    if KIND == 'velocity':
        balance.single_velocity = _scaled(balance.single_velocity)
        _log('balance')


def _scaled_in_place(function, scale):
    """Wrap a function whose result `scale` multiplies by FACTOR where it stands."""
    def mutated(*args, **kwargs):
        result = function(*args, **kwargs)
        scale(result)
        return result
    return mutated


def _scale_law(fit) -> None:
    for entry in fit.law.values():
        for key in ('value', 'low', 'high'):
            entry[key] *= FACTOR


def _scale_ratios(row: dict) -> None:
    for key in ('identified_alpha', 'identified_beta'):
        if key in row:
            row[key] *= FACTOR


def _identify(identify) -> None:
    # fit_of, not fit: comparison.identified_law (`crawler identify`, the estimator) takes
    # fit_of by name and never calls fit
    if KIND == 'identified':
        identify.fit_of = _scaled_in_place(identify.fit_of, _scale_law)
        _log('identify')


def _estimation(estimation) -> None:
    if KIND == 'cycle_identified':
        estimation.breather_ratios = _scaled_in_place(estimation.breather_ratios,
                                                      _scale_ratios)
        _log('estimation')


PATCHES = {'crawler_ros.core.kernel': _kernel, 'crawler_ros.core.balance': _balance,
           'crawler_ros.core.identify': _identify, 'crawler_ros.core.estimation': _estimation}


class _Loader(importlib.abc.Loader):
    """The module's own loader, then the patch, before anyone imports a name from it."""

    def __init__(self, loader, patch):
        self.loader, self.patch = loader, patch

    def create_module(self, spec):
        return self.loader.create_module(spec)

    def exec_module(self, module):
        self.loader.exec_module(module)
        self.patch(module)


class _Finder(importlib.abc.MetaPathFinder):
    """Finds the modules of PATCHES as the other finders do, and wraps their loaders."""

    def find_spec(self, name, path, target=None):
        if name not in PATCHES:
            return None
        for finder in sys.meta_path:
            if finder is self or not hasattr(finder, 'find_spec'):
                continue
            spec = finder.find_spec(name, path, target)
            if spec is not None:
                spec.loader = _Loader(spec.loader, PATCHES[name])
                return spec
        return None


if KIND:
    sys.meta_path.insert(0, _Finder())
