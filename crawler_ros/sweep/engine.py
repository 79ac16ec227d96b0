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
The engine: tasks (chunks) through the evaluator, in this process or on a Dask cluster.

An engine has `results(function, shared, tasks)`, yielding function(shared, task) per task
as each finishes. InProcess runs them in order here (`crawler paper`, the tests' reference);
cluster.Cluster runs the same function on dask.distributed workers. `sweep()` runs a
sweep's missing chunks on an engine into its store, with a progress bar.
"""

import sys
import threading
import time
from typing import Any, Callable, Iterable, Iterator, Optional, TextIO, TYPE_CHECKING, Union

from crawler_ros.sweep import grid
from crawler_ros.sweep.evaluate import block_of, evaluate_chunk
from crawler_ros.sweep.spec import Spec
from crawler_ros.sweep.store import Store

if TYPE_CHECKING:    # dask loads when a sweep runs on a cluster, not for InProcess
    from crawler_ros.sweep.cluster import Cluster


class InProcess:
    """Run every task here, one after another."""

    def describe(self) -> str:
        """Return one line: what runs the tasks."""
        return 'in-process (no cluster)'

    def dashboard(self) -> str:
        """Return '' (no dashboard)."""
        return ''

    def results(self, function: Callable[[Any, Any], Any], shared: Any,
                tasks: Iterable[Any]) -> Iterator[Any]:
        """Yield function(shared, task) for every task, in order."""
        for task in tasks:
            yield function(shared, task)

    def close(self) -> None:
        """Nothing to close."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def sweep(spec: Spec, store: Store, engine: Union[InProcess, 'Cluster'],
          stream: Optional[TextIO] = None, stop: Optional[threading.Event] = None) -> dict:
    """
    Compute and store every chunk of `spec` that `store` is missing, on `engine`.

    `stop` (a threading.Event, optional): once set, KeyboardInterrupt after the chunk
    being stored (a signal handler's own KeyboardInterrupt can land where Python ignores
    it: in a weakref or __del__ callback). Returns {'chunks', 'computed', 'points',
    'seconds'}: the sweep's chunks, those computed in this run and their points, and the
    wall time.
    """
    stream = stream or sys.stderr
    todo = store.missing()
    block = block_of(spec)
    sizes = {k: grid.points_of(grid.slices(spec.shape, block, k)) for k in todo}
    start = time.monotonic()
    bar = _bar(sum(sizes.values()), stream)
    computed = 0
    try:
        for result in engine.results(evaluate_chunk, spec, todo):
            store.write(result)
            computed += 1
            bar.update(sizes[result['index']])
            if stop is not None and stop.is_set():
                raise KeyboardInterrupt
    finally:
        bar.close()
    return {'chunks': store.chunks, 'computed': computed, 'points': sum(sizes.values()),
            'seconds': time.monotonic() - start}


def _bar(total: int, stream):
    from tqdm import tqdm
    interactive = hasattr(stream, 'isatty') and stream.isatty()
    return tqdm(total=total, unit='pt', unit_scale=True, file=stream, smoothing=0.05,
                mininterval=0.5 if interactive else 5.0, desc='crawler sweep',
                dynamic_ncols=interactive)
