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
The sweep on dask.distributed: a LocalCluster of this machine, or an existing cluster.

By default one worker process per core (one thread each: the kernel's own threads are
turned off on the workers), listening on 127.0.0.1 only. `--scheduler tcp://HOST:PORT`
connects to a cluster started elsewhere (dask-jobqueue, Kubernetes, SSH, `dask
scheduler` plus `dask worker`); nothing else is needed from us but crawler_ros installed
on the workers. A worker plugin warms the compiled kernel once per worker process, with
a writable numba cache. Tasks go out a few per worker thread at a time and come back as
they finish; the scheduler retries the tasks of a worker that dies.
"""

import importlib.util
import logging
import os
import tempfile
from typing import Any, Callable, Iterable, Iterator, Optional

from crawler_ros.core import params as schema
import dask
from distributed import as_completed, Client, LocalCluster, Worker
from distributed.diagnostics.plugin import WorkerPlugin

CONNECT_TIMEOUT_S = 4.0
IN_FLIGHT_PER_THREAD = 2


class ClusterError(schema.ParamError):
    """A cluster that cannot be started or reached; one line naming it."""


class WarmKernel(WorkerPlugin):
    """On every worker (and every restarted one): a writable numba cache, then the kernel."""

    name = 'crawler-warm-kernel'

    def setup(self, worker: Worker) -> None:
        """Make the numba cache writable, one kernel thread per task, and compile or load."""
        os.environ['CRAWLER_THREADS'] = '1'     # Dask runs one task per thread already
        from crawler_ros.core import jit
        if not jit._cache_usable():
            os.environ['NUMBA_CACHE_DIR'] = os.path.join(
                tempfile.gettempdir(), f'crawler_ros-numba-{os.getuid()}')
        from crawler_ros.core import kernel
        kernel.warm()


class Cluster:
    """A dask.distributed client: its own LocalCluster, or connected to `scheduler`."""

    def __init__(self, scheduler: Optional[str] = None, workers: Optional[int] = None):
        self.cluster = None
        if scheduler:
            self.client = _connect(scheduler)
        else:
            with dask.config.set(_local_config()):
                self.cluster = LocalCluster(
                    n_workers=workers or _cores(), threads_per_worker=1, processes=True,
                    host='127.0.0.1', dashboard_address='127.0.0.1:0',
                    silence_logs=logging.ERROR)
            self.client = Client(self.cluster)
        self.client.register_plugin(WarmKernel())

    def describe(self) -> str:
        """Return one line: what runs the tasks, and where."""
        workers = self.client.scheduler_info(n_workers=-1)['workers']
        threads = sum(w['nthreads'] for w in workers.values())
        what = (f'LocalCluster of {len(workers)} worker processes on 127.0.0.1'
                if self.cluster else f'cluster at {self.client.scheduler.address}')
        return f'{what}, {threads} threads; scheduler {self.client.scheduler.address}'

    def dashboard(self) -> str:
        """Return the dashboard's address, or '' where there is none (no bokeh)."""
        if self.cluster is not None and importlib.util.find_spec('bokeh') is None:
            return ''
        return self.client.dashboard_link or ''

    def results(self, function: Callable[[Any, Any], Any], shared: Any,
                tasks: Iterable[Any]) -> Iterator[Any]:
        """Yield function(shared, task) for every task, in the order they finish."""
        tasks = list(tasks)
        if not tasks:
            return
        # a task's result, not scattered data: a scattered value whose holders all die is
        # lost for good ("lose scattered data, which can't be recovered"), a result is
        # computed again from its task
        shared_future = self.client.submit(_identity, shared, pure=False)
        threads = sum(self.client.nthreads().values()) or 1
        window = max(4, IN_FLIGHT_PER_THREAD * threads)
        pending = iter(tasks)
        running = as_completed()
        submitted = {}
        for task in _take(pending, window):
            future = self.client.submit(function, shared_future, task, pure=False)
            submitted[future.key] = future
            running.add(future)
        try:
            for future in running:
                result = future.result()
                submitted.pop(future.key, None)
                future.release()
                for task in _take(pending, 1):
                    following = self.client.submit(function, shared_future, task, pure=False)
                    submitted[following.key] = following
                    running.add(following)
                yield result
        finally:
            self.client.cancel(list(submitted.values()))

    def close(self) -> None:
        """Close the client, and the LocalCluster if it is ours."""
        try:
            self.client.close(timeout=10)
        finally:
            if self.cluster is not None:
                self.cluster.close(timeout=10)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _local_config() -> dict:
    """
    Return the Dask settings of our LocalCluster's workers (docs/sweep.md, pitfalls).

    Without MALLOC_TRIM_THRESHOLD_=65536 (the nanny's default environment: glibc then
    maps every large array afresh, and its pages fault in at every use) and without the
    statistical profiler (a thread that samples every 10 ms): a chunk of the 10^6 map took
    0.36 to 0.44 s of its thread's CPU on a worker, 0.24 s in a plain process.
    """
    environ = dict(dask.config.get('distributed.nanny.pre-spawn-environ', {}))
    environ.pop('MALLOC_TRIM_THRESHOLD_', None)
    return {'distributed.nanny.pre-spawn-environ': environ,
            'distributed.worker.profile.enabled': False}


def _take(iterator, count: int) -> list:
    out = []
    for item in iterator:
        out.append(item)
        if len(out) >= count:
            break
    return out


def _cores() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return max(1, os.cpu_count() or 1)


def _connect(address: str) -> Client:
    if '://' not in address or not address.split('://', 1)[1]:
        raise ClusterError(f'--scheduler: expected tcp://HOST:PORT, got {address!r}')
    try:
        return Client(address, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError) as error:
        reason = str(error).splitlines()[0] if str(error) else type(error).__name__
        raise ClusterError(f'--scheduler {address}: cannot reach the scheduler within '
                           f'{CONNECT_TIMEOUT_S:g} s ({reason})') from None


def _identity(value: Any) -> Any:
    return value
