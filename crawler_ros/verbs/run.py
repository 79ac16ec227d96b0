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

"""`crawler run`: the nodes as processes, N cycles, the table, the bag (crawler_ros.run)."""

import argparse
import json
from typing import TYPE_CHECKING

from crawler_ros import system, tables
from crawler_ros.core import params as schema
from crawler_ros.verbs import add_verb, params_arguments, resolve_params, Subparsers

if TYPE_CHECKING:  # the run's modules load when it runs
    from crawler_ros.run import RunOutcome


def add_parser(verbs: Subparsers) -> None:
    """Add `crawler run`."""
    run = add_verb(verbs, 'run', main, help='start the four nodes as processes, run N '
                   'cycles, print the table, leave the bag')
    params_arguments(run)
    run.add_argument('--bag', metavar='DIR', help='bag directory (default bags/<time>)')
    run.add_argument('--storage', choices=schema.STORAGES, help='bag storage (default mcap)')
    # rosbag2's `ros2 bag record` options, with its meanings
    run.add_argument('--max-bag-size', type=int, metavar='BYTES',
                     help='start a new bag file once one has this size (default 0: one file)')
    run.add_argument('--max-bag-duration', type=int, metavar='S',
                     help='start a new bag file once one spans this long (default 0: one file)')
    run.add_argument('--no-bag', action='store_true', help='do not record')
    run.add_argument('--fast', action='store_true',
                     help='sim time: as fast as the simulator keeps up, /clock from it')
    run.add_argument('--namespace', default=system.DEFAULT_NAMESPACE, metavar='NS',
                     help=f'ROS namespace of this crawler (default {system.DEFAULT_NAMESPACE})')
    run.add_argument('--log-level', default='info', choices=system.LOG_LEVELS,
                     metavar='LEVEL', help='log level of the nodes: '
                     f'{", ".join(system.LOG_LEVELS)} (default info)')
    run.add_argument('--timeout', type=float, metavar='S',
                     help='give up after S seconds (default: from the cycles and period)')
    run.add_argument('--robot-odom', metavar='TOPIC',
                     help="a real robot's odometry (nav_msgs/Odometry, any QoS): the "
                     'estimator reads it, the simulator runs beside it as the twin')
    run.add_argument('--robot-commands', metavar='TOPIC',
                     help='with --robot-odom: also send the stroke as ros2_control commands '
                     'on TOPIC (commands.output: forward_command unless joint_trajectory)')


def main(args: argparse.Namespace) -> int:
    """Run the crawler, print its table (or JSON), check the bag; the exit code."""
    from crawler_ros import run
    request = run.RunRequest(
        resolve_params(args), fast=args.fast, namespace=args.namespace,
        log_level=args.log_level, timeout=args.timeout, robot_odom=args.robot_odom or '',
        robot_commands=args.robot_commands or '', record=not args.no_bag, bag=args.bag,
        storage=args.storage, max_bag_size=args.max_bag_size,
        max_bag_duration=args.max_bag_duration)
    outcome = run.run(request)
    if not outcome.refusal:
        print(report(outcome, args.json))
    return run.finish(outcome)


def report(outcome: 'RunOutcome', as_json: bool) -> str:
    """Return the per-cycle table of a run (with a robot, its twin and summary), or JSON."""
    params, twin = outcome.params, outcome.twin
    rows = [tables.cycle_row(c, r.t_start, r.t_end, r.measured, r.predicted)
            for c, r in sorted(outcome.rows.items())]
    unjudged = [c for c in range(1, params['gait.cycles'] + 1) if c not in outcome.rows]
    if as_json:
        document = tables.json_document(params, outcome.prediction, rows)
        if twin is not None:
            document.update(twin.document(), unjudged=unjudged)
        if outcome.notes:
            document['notes'] = list(outcome.notes)
        return json.dumps(document, indent=2)
    mode = 'fast (sim time)' if params['sim.fast'] else 'real time'
    lines = [f'note: {note}' for note in outcome.notes]
    lines.append(tables.format_table(rows, outcome.prediction, f'crawler run, {mode}: '
                                     + tables.header(params, outcome.stroke)))
    if twin is not None and unjudged:
        lines.append('unjudged: cycle(s) ' + ', '.join(map(str, unjudged))
                     + ' (no odometry sample bracketing a boundary)')
    return '\n'.join(lines + (twin.lines() if twin is not None else []))
