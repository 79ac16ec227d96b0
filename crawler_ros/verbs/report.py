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

"""`crawler report BAG`: figures and a summary of a recorded run (crawler_ros.report)."""

import argparse
import json

from crawler_ros.verbs import add_verb, bag_argument, Subparsers


def add_parser(verbs: Subparsers) -> None:
    """Add `crawler report`."""
    verb = add_verb(
        verbs, 'report', main, help='plots from a bag: x1(t), the body over time, measured vs '
        'predicted',
        description='Plot a recorded run (PNG) and summarize it in a README.md: x1(t) with '
        'the cycles, the segment lengths and strain over time, measured vs predicted '
        'displacement per cycle.')
    bag_argument(verb, json_help='print the paths written as JSON')
    verb.add_argument('--out', metavar='DIR', help='output directory (default BAG/report)')


def main(args: argparse.Namespace) -> int:
    """Write the report; print the paths written."""
    from crawler_ros.report import report
    written = report(args.bag, args.out)
    if args.json:
        print(json.dumps(written, indent=2))
    else:
        print('\n'.join(f'wrote {p}' for p in written.values()))
    return 0
