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
The verbs of the `crawler` command, one module each, as ros2cli has them.

A verb module has `add_parser(verbs)` (its arguments) and `main(args) -> int`: it turns
the argparse Namespace into plain values, calls the functions that do the work (they take
no argparse object) and prints. What they raise for bad input (ParamError, BagError,
InstallError) is one line and exit 2.
"""

import argparse
from typing import Callable

# What `add_subparsers()` returns: the verbs' parsers are added to it.
Subparsers = argparse._SubParsersAction
# In the order `crawler --help` lists them.
VERBS = ('simulate', 'run', 'bag', 'report', 'paper', 'sweep', 'bench', 'identify', 'design')


def add_verb(verbs: Subparsers, name: str, main: Callable[[argparse.Namespace], int],
             **texts: str) -> argparse.ArgumentParser:
    """
    Add a verb (or a sub-verb) that runs `main(args)`.

    Args:
        verbs: the subparsers to add it to.
        name: its name.
        main: what runs it.
        **texts: argparse's `help`, `description`.

    Returns:
        Its parser, for its arguments.
    """
    parser = verbs.add_parser(name, **texts)
    parser.set_defaults(func=main)
    return parser


def bag_argument(parser: argparse.ArgumentParser,
                 json_help: str = 'print JSON instead of text') -> None:
    """Add what a verb on one bag takes: BAG, --json."""
    parser.add_argument('bag', metavar='BAG', help='bag directory')
    if json_help:
        parser.add_argument('--json', action='store_true', help=json_help)


def override_arguments(
        parser: argparse.ArgumentParser,
        params_help: str = 'ROS 2 params file (default: the embedded config/crawler.yaml)',
        set_help: str = 'override one parameter, e.g. --set gait.type=square_wave') -> None:
    """
    Add the parameters' sources a verb reads: --params FILE, --set NAME=VALUE (repeated).

    Args:
        parser: the verb's parser.
        params_help: what the params file gives this verb.
        set_help: what one override does to this verb, with an example.
    """
    parser.add_argument('--params', metavar='FILE', help=params_help)
    parser.add_argument('--set', metavar='NAME=VALUE', action='append', default=[],
                        help=set_help)


def params_arguments(parser: argparse.ArgumentParser) -> None:
    """Add what a verb that runs a stroke takes: --params, --set, --cycles, --json."""
    override_arguments(parser)
    parser.add_argument('--cycles', type=int, metavar='N',
                        help='cycles to run (default: gait.cycles, or 3 if it is 0)')
    parser.add_argument('--json', action='store_true', help='print JSON instead of a table')


def resolve_params(args: argparse.Namespace) -> dict:
    """Return the parameters `params_arguments` asked for (inputs.resolve_params)."""
    from crawler_ros.inputs import resolve_params as resolve
    return resolve(args.params, args.set, args.cycles)
