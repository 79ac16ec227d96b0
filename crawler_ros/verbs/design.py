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

"""`crawler design`: the best stroke for a body, a law and limits (crawler_ros.design)."""

import argparse

from crawler_ros.verbs import add_verb, override_arguments, Subparsers


def add_parser(verbs: Subparsers) -> None:
    """Add `crawler design`."""
    verb = add_verb(
        verbs, 'design', main,
        help='design the best stroke for a law, a body and the hardware limits',
        description='Search the stroke families (docs/design.md) for the stroke that '
        'maximises the objective within commands.min_length, max_length, max_rate and '
        "max_force, on the params file's law or on an identified one (--law).")
    override_arguments(
        verb, 'ROS 2 params file: body, friction, commands.* limits, gait.rate',
        'override one parameter, e.g. --set commands.max_rate=0.5')
    verb.add_argument('--law', metavar='FILE',
                      help='the law: the JSON of `crawler identify --json` (default: the '
                      "params file's friction)")
    verb.add_argument('--objective', required=True, metavar='OBJ',
                      help='speed (mean velocity [m/s]), displacement (per unit of actuator '
                      'travel [m/m]) or efficiency (displacement per energy dissipated '
                      '[m/J])')
    verb.add_argument('--family', metavar='F',
                      help='one family (breathing, constant_length, composite_stride, '
                      'square_wave, peristaltic_wave, polygon, loop); default: all, the best')
    verb.add_argument('--robust', action='store_true',
                      help='maximise the 10 %% quantile over laws within the identified '
                      'intervals (needs --law)')
    verb.add_argument('--out', metavar='DESIGN.yaml',
                      help='write the design as a params file (and DESIGN.png beside it)')
    verb.add_argument('--figure', metavar='PNG', help='where the figure goes (default: '
                      'beside --out)')
    verb.add_argument('--max-period', type=float, default=60.0, metavar='S',
                      help='the longest cycle searched [s] (default 60)')
    verb.add_argument('--seed', type=int, default=0, help='seed of the search (default 0)')
    verb.add_argument('--json', action='store_true', help='print JSON instead of text')


def main(args: argparse.Namespace) -> int:
    """Design and print (exit 2 on bad input: nothing written)."""
    from crawler_ros.design import command
    return command.run(args.params, args.set, args.law, args.objective, args.family,
                       args.robust, args.out, args.figure, args.max_period, args.seed,
                       args.json)
