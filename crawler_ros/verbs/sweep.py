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

"""`crawler sweep`: maps on Dask into Zarr (crawler_ros/sweep/), and `crawler sweep plot`."""

import argparse
import sys

from crawler_ros.core.params import ParamError
from crawler_ros.verbs import add_verb, Subparsers


def add_parser(verbs: Subparsers) -> None:
    """Add `crawler sweep` (and its `plot`)."""
    sweep = add_verb(
        verbs, 'sweep', main, help='maps over any parameters (friction.*, gait.*, body.*) on '
        'Dask, into Zarr, resumable; `crawler sweep plot` draws them',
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


def main(args: argparse.Namespace) -> int:
    """Run a sweep, or draw one (`plot`)."""
    if args.target == 'plot':
        if args.scheduler or args.workers is not None:
            raise ParamError('--scheduler, --workers: not for crawler sweep plot')
        from crawler_ros.sweep import plot
        path = plot.draw(args.result, args.x, args.y, args.z, args.out, args.at)
        print(f'crawler sweep: wrote {path}', file=sys.stderr)
        return 0
    for name in ('result', 'x', 'y', 'z', 'at'):
        if getattr(args, name):
            raise ParamError(f'{name if name == "result" else "--" + name}: only for '
                             'crawler sweep plot')
    from crawler_ros.sweep.run import run_sweep
    return run_sweep(args.target, args.out, args.scheduler, args.workers)
