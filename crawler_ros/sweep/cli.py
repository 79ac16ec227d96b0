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
`crawler sweep`: the verb, a thin adapter over spec, cluster, store, engine and plot.

    crawler sweep SPEC.yaml --out RESULT.zarr [--scheduler ADDRESS] [--workers K]
    crawler sweep plot RESULT.zarr --x AXIS --y AXIS --z OUTPUT [--out PNG] [--at NAME=VALUE]

dask, zarr and matplotlib are imported when the verb runs, not when `crawler` builds its
parser.
"""

import argparse
import signal
import sys
import time

from crawler_ros.core import params as schema


def add_parser(verbs) -> None:
    """Add the `sweep` verb to the `crawler` command's subparsers."""
    sweep = verbs.add_parser(
        'sweep', help='maps over any parameters (friction.*, gait.*, body.*) on Dask, '
        'into Zarr, resumable; `crawler sweep plot` draws them',
        usage='crawler sweep SPEC.yaml --out RESULT.zarr [--scheduler ADDRESS] '
        '[--workers K]\n       crawler sweep plot RESULT.zarr --x AXIS --y AXIS --z OUTPUT '
        '[--out PNG] [--at NAME=VALUE]',
        description='Run the sweep SPEC.yaml names (docs/sweep.md) into RESULT.zarr, chunk '
        'by chunk; run it again to compute only the chunks that are missing. With `plot`, '
        'draw OUTPUT over two axes of a stored sweep.')
    sweep.add_argument('target', metavar='SPEC.yaml | plot',
                       help='the sweep spec, or the word plot')
    sweep.add_argument('result', nargs='?', metavar='RESULT.zarr',
                       help='plot: the store to draw')
    sweep.add_argument('--out', metavar='PATH', help='the Zarr store to write (a sweep); the '
                       'PNG to write (plot; default RESULT_Z.png beside the store)')
    sweep.add_argument('--scheduler', metavar='ADDRESS',
                       help='run on the Dask cluster at tcp://HOST:PORT instead of a '
                       'LocalCluster of this machine')
    sweep.add_argument('--workers', type=int, metavar='K',
                       help='LocalCluster worker processes (default: one per core; 0: in '
                       'this process, no cluster)')
    sweep.add_argument('--x', metavar='AXIS', help='plot: the horizontal axis')
    sweep.add_argument('--y', metavar='AXIS', help='plot: the vertical axis')
    sweep.add_argument('--z', metavar='OUTPUT', help='plot: the output drawn')
    sweep.add_argument('--at', metavar='NAME=VALUE', action='append', default=[],
                       help='plot: the value of another axis (nearest; default its first)')
    sweep.set_defaults(func=cmd_sweep)


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run a sweep, or draw one (`plot`)."""
    if args.target == 'plot':
        return _plot(args)
    for name in ('result', 'x', 'y', 'z'):
        if getattr(args, name) is not None:
            raise schema.ParamError(f'{name if name == "result" else "--" + name}: only '
                                    'for crawler sweep plot')
    if args.at:
        raise schema.ParamError('--at: only for crawler sweep plot')
    return run_sweep(args.target, args.out, args.scheduler, args.workers)


def run_sweep(spec_path: str, out: str, scheduler: str = None, workers: int = None,
              stream=None) -> int:
    """Check everything, start or reach the engine, then compute what `out` is missing."""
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
    _stop_on_signals()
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
            done = sweep(spec, store, engine, stream)
        except KeyboardInterrupt:
            left = len(store.missing())
            _say(stream, f'interrupted: {store.chunks - left} of {store.chunks} chunks '
                 f'stored in {out}; run the same command again to compute the {left} left')
            return 130
    rate = done['points'] / done['seconds'] if done['seconds'] > 0 else 0.0
    _say(stream, f'{done["computed"]} chunks ({done["points"]} points) computed in '
         f'{done["seconds"]:.1f} s ({rate:.0f} points/s); {out} holds all {store.chunks} '
         f'({time.monotonic() - began:.1f} s in all, the start of the engine included)')
    return 0


def _stop_on_signals() -> None:
    """
    Make SIGINT and SIGTERM stop the sweep as Ctrl-C does (KeyboardInterrupt).

    A process started in the background by a non-interactive shell inherits SIGINT
    ignored, and Python then installs no handler of its own: the sweep would not stop.
    """
    def interrupt(signum, frame):
        raise KeyboardInterrupt
    signal.signal(signal.SIGINT, interrupt)
    signal.signal(signal.SIGTERM, interrupt)


def _engine(scheduler, workers):
    if workers == 0:
        from crawler_ros.sweep.engine import InProcess
        return InProcess()
    from crawler_ros.sweep.cluster import Cluster
    return Cluster(scheduler, workers)


def _plot(args) -> int:
    from crawler_ros.sweep import plot
    if args.scheduler or args.workers is not None:
        raise schema.ParamError('--scheduler, --workers: not for crawler sweep plot')
    path = plot.draw(args.result, args.x, args.y, args.z, args.out, args.at)
    _say(sys.stderr, f'wrote {path}')
    return 0


def _say(stream, text: str) -> None:
    print(f'crawler sweep: {text}', file=stream, flush=True)
