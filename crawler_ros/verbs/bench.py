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

"""`crawler bench`: speed figures of the core, the batch API and the system (crawler_ros.bench)."""

import argparse
import json

from crawler_ros.verbs import add_verb, Subparsers


def add_parser(verbs: Subparsers) -> None:
    """Add `crawler bench`."""
    bench = add_verb(verbs, 'bench', main, help='time the core, the batch API and the system '
                     '(balance, cycles, batch, fast mode, latency, recorder)')
    bench.add_argument('--json', action='store_true', help='print JSON instead of a table')
    bench.add_argument('--quick', action='store_true',
                       help='few repeats, no system figures (a smoke test)')
    bench.add_argument('--design', action='store_true',
                       help='the design figures alone (crawler design at N = 4, 10, 100)')


def main(args: argparse.Namespace) -> int:
    """Measure and print the figures."""
    from crawler_ros import bench
    if args.design:
        figures = bench.design_figures()
        print(json.dumps(figures, indent=2) if args.json else bench.format_design(figures))
        return 0
    figures = bench.run(quick=args.quick)
    print(json.dumps(figures, indent=2) if args.json else bench.format_figures(figures))
    return 0
