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

"""`crawler paper`: the paper's results by simulation, beside its closed forms (paper/)."""

import argparse
import sys

from crawler_ros.verbs import add_verb, Subparsers


def add_parser(verbs: Subparsers) -> None:
    """Add `crawler paper`."""
    paper = add_verb(
        verbs, 'paper', main, help="reproduce the paper's tables and figures by simulation, "
        'beside its closed forms',
        description="Reproduce the paper's results (Table 1, (3.15), (3.17), "
        'section 3.3, Fig. 6, Fig. 7, Table 2) by exact simulation beside the closed forms, '
        'the convergence of N-segment square waves, and the errors of the paper, as '
        'DIR/README.md with PNG figures.')
    paper.add_argument('--out', default='paper', metavar='DIR',
                       help='output directory (created if needed; default ./paper)')
    paper.add_argument('--quick', action='store_true',
                       help='coarser grids and fewer segments (under two minutes)')
    paper.add_argument('--json', action='store_true',
                       help='also write DIR/paper.json with the numbers of every item')


def main(args: argparse.Namespace) -> int:
    """Write the paper's report; exit 2 if the directory cannot be made."""
    from crawler_ros.paper import write_paper
    try:
        readme, figures, elapsed = write_paper(args.out, args.quick, args.json)
    except OSError as error:
        print(f'crawler paper: error: cannot create {args.out}: {error.strerror}',
              file=sys.stderr)
        return 2
    print(f'crawler paper: wrote {readme} and {figures} figures in {elapsed:.1f} s',
          file=sys.stderr, flush=True)
    return 0
