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
`crawler sweep SPEC.yaml --out RESULT.zarr`: a sweep from its spec to its store (no argparse).

Checks the spec and an existing store, starts or reaches the engine (a LocalCluster, a
cluster at a scheduler's address, or this process), then computes the missing chunks.
crawler_ros/verbs/sweep.py is the verb over it. dask and zarr are imported here, when a
sweep runs, not when `crawler` builds its parser.
"""

import signal
import sys
import threading
import time
from types import FrameType
from typing import NoReturn, Optional, TextIO

from crawler_ros.core import params as schema


def run_sweep(spec_path: str, out: str, scheduler: Optional[str] = None,
              workers: Optional[int] = None, stream: Optional[TextIO] = None) -> int:
    """
    Check everything, start or reach the engine, then compute what `out` is missing.

    Args:
        spec_path: SPEC.yaml.
        out: the Zarr store (created, or resumed if it holds this sweep).
        scheduler: a Dask scheduler's address (tcp://HOST:PORT), or None for a LocalCluster.
        workers: LocalCluster worker processes (None: one per core; 0: this process).
        stream: where the lines and the progress bar go (default stderr).

    Returns:
        0 when every chunk is stored, 130 when interrupted (what was stored is kept).
    """
    stream = stream or sys.stderr
    began = time.monotonic()
    from crawler_ros.sweep import spec as specs, store as stores
    if not out:
        raise schema.ParamError('--out: the Zarr store to write is required')
    if workers is not None and (workers < 0 or scheduler):
        raise schema.ParamError('--workers: the cluster at --scheduler has its own workers'
                                if scheduler else f'--workers must be >= 0, got {workers}')
    spec = specs.load(spec_path)
    resumed = stores.check_existing(out, spec)
    stop = _stop_on_signals()
    with _engine(scheduler, workers) as engine:
        store = stores.open_store(out, spec)
        _say(stream, f'{spec.points} points ({" x ".join(map(str, spec.shape))} over '
             f'{", ".join(spec.dims)}) in {store.chunks} chunks of up to '
             f'{spec.chunk}; outputs {", ".join(spec.outputs)} -> {out}')
        _say(stream, engine.describe())
        if engine.dashboard():
            _say(stream, f'dashboard {engine.dashboard()}')
        todo = len(store.missing())
        _say(stream, f'{store.chunks - todo} of {store.chunks} chunks stored already'
             + (' (resumed)' if resumed else '') + f'; computing {todo}')
        from crawler_ros.sweep.engine import sweep
        try:
            done = sweep(spec, store, engine, stream, stop)
        except KeyboardInterrupt:
            left = len(store.missing())
            _say(stream, f'interrupted: {store.chunks - left} of {store.chunks} chunks '
                 f'stored in {out}; run the same command again to compute the {left} left')
            return 130
        except _engine_failures() as error:
            # the cluster gave up (a chunk killed its workers allowed-failures times, or the
            # scheduler went away): what is stored stays, and a rerun resumes from it
            left = len(store.missing())
            detail = (str(error).split('. ')[0].splitlines() or ['no detail'])[0]
            _say(stream, f'the cluster failed ({type(error).__name__}: {detail}); '
                 f'{store.chunks - left} of {store.chunks} chunks stored in {out}; run the '
                 f'same command again to compute the {left} left')
            return 1
    rate = done['points'] / done['seconds'] if done['seconds'] > 0 else 0.0
    _say(stream, f'{done["computed"]} chunks ({done["points"]} points) computed in '
         f'{done["seconds"]:.1f} s ({rate:.0f} points/s); {out} holds all {store.chunks} '
         f'({time.monotonic() - began:.1f} s in all, the start of the engine included)')
    return 0


def _engine_failures() -> tuple:
    """Return the exceptions by which a Dask cluster says it cannot finish the sweep."""
    from distributed import KilledWorker
    from distributed.comm.core import CommClosedError
    return (KilledWorker, CommClosedError, TimeoutError)


def _stop_on_signals() -> threading.Event:
    """
    Make SIGINT and SIGTERM stop the sweep as Ctrl-C does (KeyboardInterrupt).

    A process started in the background by a non-interactive shell inherits SIGINT
    ignored, and Python then installs no handler of its own: the sweep would not stop.
    The handler's KeyboardInterrupt is lost if it lands in a callback whose exceptions
    Python ignores (a weakref's, seen once in 4 runs of the SIGINT test): the Event it
    sets stops the sweep after the next chunk stored.
    """
    stop = threading.Event()

    def interrupt(signum: int, frame: Optional[FrameType]) -> NoReturn:
        """Set the Event, then stop the sweep where it is (KeyboardInterrupt)."""
        stop.set()
        raise KeyboardInterrupt
    signal.signal(signal.SIGINT, interrupt)
    signal.signal(signal.SIGTERM, interrupt)
    return stop


def _engine(scheduler, workers):
    if workers == 0:
        from crawler_ros.sweep.engine import InProcess
        return InProcess()
    from crawler_ros.sweep.cluster import Cluster
    return Cluster(scheduler, workers)


def _say(stream, text: str) -> None:
    print(f'crawler sweep: {text}', file=stream, flush=True)
