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
How fast `crawler sweep` is: the figures of `crawler bench` (docs/benchmarks.md, Sweeps).

- points/s of one map of 10^5 points (breathing at N = 10, 200 setpoints/s, Bingham
  laws; 20 chunks of 5 strokes on 1000 laws) on LocalClusters of 1 and 2 worker
  processes (alternating, the best of three each), and in this process, with the
  scaling from 1 to 2 workers, the cores the workers got (their CPU seconds over the
  wall time: on a loaded host, what bounds the scaling) and their points per CPU second;
- the overhead per task: tiny chunks (one point each) through the same path (scheduler,
  result, store, record), the wall time less the compute time the workers report;
- the store's write time per chunk of 10^3 to 10^6 points (the client writes every
  chunk, outputs and record);
- a projection for 100 nodes, from the figures above and what it assumes of a node.
"""

import os
import tempfile
import time

from crawler_ros.sweep import spec as specs
from crawler_ros.sweep.engine import InProcess, sweep
from crawler_ros.sweep.store import open_store
import numpy as np

MAP = {'set': {'body.segments': 10, 'friction.tau_plus': 1.0, 'friction.mu_minus': 0.5,
               'friction.mu_plus': 0.2},
       'axes': {'gait.amplitude': {'linspace': [0.05, 0.3, 100]},
                'friction.tau_minus': {'linspace': [1.0, 5.0, 1000]}},
       'outputs': ['displacement', 'speed', 'sign'], 'chunk': 5000}
TINY = {'axes': {'friction.tau_minus': {'linspace': [1.0, 5.0, 200]}},
        'set': {'gait.rate': 10.0}, 'outputs': ['displacement'], 'chunk': 1}
NODES, CORES_PER_NODE = 100, 32          # the projection's cluster (an assumption)
REPEATS = 3
# Dask's best practices give 200 us to 1 ms of overhead a task: 1 ms taken
SCHEDULER_TASKS_PER_S = 1000.0


def _run(document: dict, engine, directory: str) -> dict:
    spec = specs.parse(document)
    store = open_store(os.path.join(directory, f'{time.monotonic_ns()}.zarr'), spec)
    with open(os.devnull, 'w') as quiet:
        done = sweep(spec, store, engine, quiet)
    done['compute_s'] = float(np.sum(store.group['chunk_record'][:, 3]))
    return done


def _cluster(workers: int):
    from crawler_ros.sweep.cluster import Cluster
    return Cluster(None, workers)


def rates(directory: str, quick: bool) -> dict:
    """
    Return points/s of MAP in process and on 1 and 2 worker processes, and the scaling.

    The cluster runs alternate, 1 then 2 workers, REPEATS times (once with quick): on a
    shared host the load moves between runs; each figure is the best of its runs (the one
    the load disturbed least), every run is listed.
    """
    amplitudes = 10 if quick else 100
    document = dict(MAP, axes=dict(MAP['axes'], **{'gait.amplitude': {
        'linspace': [0.05, 0.3, amplitudes]}}))
    from crawler_ros.core import kernel
    kernel.warm()       # the workers' plugin warms theirs before they run a task
    runs = {'in_process': [], '1': [], '2': []}
    cores, per_cpu_s, load = {'1': [], '2': []}, {'1': [], '2': []}, []
    with InProcess() as engine:
        runs['in_process'].append(_rate(_run(document, engine, directory)))
    for _ in range(1 if quick else REPEATS):
        for workers in (1, 2):
            with _cluster(workers) as engine:
                load.append(round(os.getloadavg()[0], 2))
                before = _worker_cpu_s(engine)
                done = _run(document, engine, directory)
                used = _worker_cpu_s(engine) - before
            runs[str(workers)].append(_rate(done))
            cores[str(workers)].append(round(used / done['seconds'], 3))
            per_cpu_s[str(workers)].append(round(done['points'] / max(used, 1e-9), 1))
    best = {name: max(values) for name, values in runs.items()}
    return {'points': 1000 * amplitudes, 'points_per_s': best, 'runs': runs,
            'scaling_2_over_1': round(best['2'] / best['1'], 3),
            'cores_used': cores, 'points_per_worker_cpu_s': per_cpu_s, 'load_average': load}


def _worker_cpu_s(engine) -> float:
    """Return the CPU seconds (user and system) the cluster's worker processes have used."""
    return sum(t[0] + t[1] for t in engine.client.run(os.times).values())


def _rate(done: dict) -> float:
    return round(done['points'] / done['seconds'], 1)


def task_overhead(directory: str) -> dict:
    """Return the wall time per task beyond its compute time, on 2 workers [ms]."""
    with _cluster(2) as engine:
        done = _run(TINY, engine, directory)
    tasks = done['computed']
    per_task = (done['seconds'] - done['compute_s'] / 2.0) / tasks
    return {'tasks': tasks, 'wall_s': round(done['seconds'], 3),
            'compute_s': round(done['compute_s'], 3),
            'overhead_ms_per_task': round(1e3 * per_task, 3)}


def write_times(directory: str) -> dict:
    """Return the client's time to store one chunk (outputs and record) by its points [ms]."""
    from crawler_ros.sweep import grid
    rng = np.random.default_rng(0)
    out = {}
    for points in (10 ** 3, 10 ** 4, 10 ** 5, 10 ** 6):
        spec = specs.parse(dict(MAP, chunk=points, axes=dict(MAP['axes'], **{
            'gait.amplitude': {'linspace': [0.05, 0.3, 5000]}})))
        store = open_store(os.path.join(directory, f'write{points}.zarr'), spec)
        times = []
        for k in range(5):
            region = grid.slices(spec.shape, store.block, k)
            shape = tuple(r.stop - r.start for r in region)
            values = rng.normal(size=shape)     # incompressible, as displacements are
            result = {'index': k, 'region': region, 'seconds': 0.0, 'worker': 'bench:0',
                      'outputs': {'displacement': values, 'speed': values,
                                  'sign': np.sign(values).astype(np.int8)}}
            start = time.perf_counter()
            store.write(result)
            times.append(time.perf_counter() - start)
        out[str(points)] = round(1e3 * float(np.median(times)), 2)
    return out


def projection(figures: dict) -> dict:
    """Project a 100-node cluster from the measured figures; say what bounds it."""
    per_worker = figures['rates']['points_per_s']['1']
    efficiency = figures['rates']['scaling_2_over_1'] / 2.0
    workers = NODES * CORES_PER_NODE
    compute = workers * per_worker * efficiency
    out = {'nodes': NODES, 'cores_per_node': CORES_PER_NODE, 'workers': workers,
           'per_worker_points_per_s': per_worker, 'parallel_efficiency': round(efficiency, 3),
           'scheduler_tasks_per_s': SCHEDULER_TASKS_PER_S,
           'compute_bound_points_per_s': round(compute), 'by_chunk': {}}
    for points, write_ms in figures['write_ms'].items():
        # the client stores every chunk, the scheduler runs every task: each a bound
        client = int(points) / (write_ms / 1e3)
        scheduler = SCHEDULER_TASKS_PER_S * int(points)
        bound = min(compute, client, scheduler)
        limit = ('compute' if bound == compute else 'client writes' if bound == client
                 else 'scheduler')
        out['by_chunk'][points] = {'points_per_s': round(bound), 'bound_by': limit}
    return out


def run(quick: bool = False) -> dict:
    """Measure every sweep figure (`crawler bench`)."""
    with tempfile.TemporaryDirectory(prefix='crawler-sweep-bench-') as directory:
        figures = {'rates': rates(directory, quick), 'write_ms': write_times(directory)}
        figures['overhead'] = task_overhead(directory)
    figures['projection'] = projection(figures)
    return figures
