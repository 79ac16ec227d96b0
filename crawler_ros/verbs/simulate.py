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

"""`crawler simulate`: the exact core alone, no ROS (crawler_ros.simulate)."""

import argparse
import json

from crawler_ros import tables
from crawler_ros.verbs import add_verb, params_arguments, resolve_params, Subparsers


def add_parser(verbs: Subparsers) -> None:
    """Add `crawler simulate`."""
    simulate = add_verb(verbs, 'simulate', main, help='the exact core alone, no ROS: '
                        'per-cycle displacement beside the prediction of the paper')
    params_arguments(simulate)


def main(args: argparse.Namespace) -> int:
    """Print the per-cycle table (or the JSON) of the core's simulation."""
    from crawler_ros.simulate import simulate
    params = resolve_params(args)
    rows, prediction, stroke = simulate(params)
    if args.json:
        print(json.dumps(tables.json_document(params, prediction, rows), indent=2))
    else:
        title = 'crawler simulate: ' + tables.header(params, stroke)
        print(tables.format_table(rows, prediction, title))
    return 0
