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
`crawler run`: the nodes as separate processes, found where `ros2 run` looks.

The processes, their order and arguments are `crawler_ros.system.plan()`'s (the launch
file's too), started by `crawler_ros.harness`: recorder, estimator and simulator, then,
once they are matched, the gait generator. It waits for the cycles on <namespace>/progress,
stops every process with SIGINT (the recorder last) and prints the per-cycle table (or
the JSON of `simulate`).
"""

import json
import os
import shutil
import signal
import sys
import tempfile
import time

from crawler_ros import cli, harness, robot, system, tables
from crawler_ros.core import params as schema

NODES = tuple(spec.executable for spec in system.NODES)
# kept for the callers of the former names
executable, params_file = harness.executable, harness.params_file


def add_parser(verbs):
    run = verbs.add_parser('run', help='start the four nodes as processes, run N cycles, '
                           'print the table, leave the bag')
    cli._params_arguments(run)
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
    robot.add_arguments(run)  # a real robot in the loop (crawler_ros/robot.py)
    run.set_defaults(func=cmd_run)


class Interrupted(Exception):
    """SIGINT or SIGTERM reached `crawler run`: stop the nodes it started, then exit."""


def _interrupt(signum, frame):
    raise Interrupted(signal.Signals(signum).name)


# Fast mode: how long [s] to look for another /clock source before starting (discovery).
CLOCK_LOOK = 0.5


def clock_taken(listener, seconds: float = CLOCK_LOOK) -> str:
    """One /clock per graph: '' if none is published here, else the refusal."""
    deadline = time.monotonic() + seconds
    # a publisher's node name may be discovered a moment after the publisher itself
    named_by = deadline + seconds
    while True:
        listener.spin(0.05)
        now = time.monotonic()
        sources = listener.publisher_nodes('/clock')
        named = [s for s in sources if '_UNKNOWN_' not in s]
        if named or (sources and now >= named_by):
            return (f'/clock is already published in ROS domain '
                    f'{os.environ.get("ROS_DOMAIN_ID", "0")} by {", ".join(named or sources)}: '
                    'one clock per graph, so a second fast-mode crawler is refused (use another '
                    'ROS_DOMAIN_ID, or real time)')
        if not sources and now >= deadline:
            return ''


def simulator_refusal(processes) -> str:
    """Return the fast-mode simulator's own refusal (a clock found after our look), or ''."""
    process = processes.processes.get('simulator')
    if process is None or process.returncode != 2:
        return ''
    with open(process.log_path) as log:
        return next((line.split('error: ', 1)[-1].strip() for line in log
                     if 'one clock per graph' in line), '')


def cmd_run(args) -> int:
    params = cli.resolve_params(args)
    cycles = params['gait.cycles']
    params['sim.fast'] = bool(args.fast)
    namespace = system.namespace(args.namespace)
    recording = not args.no_bag and os.path.exists(os.path.join(
        os.path.dirname(executable('crawler')), 'recorder'))
    if args.storage:
        params['recorder.storage'] = args.storage
    for name in ('max_bag_size', 'max_bag_duration'):
        if getattr(args, name) is not None:
            params[f'recorder.{name}'] = schema.check_value(f'recorder.{name}',
                                                            getattr(args, name))
    if recording:
        bag = args.bag or params['recorder.output'] or os.path.join(
            'bags', time.strftime('%Y%m%d-%H%M%S'))
        params['recorder.output'] = os.path.abspath(bag)
    stroke, friction = schema.build_stroke(params), schema.build_friction(params)
    prediction = cli.prediction_dict(stroke, friction)
    work = tempfile.mkdtemp(prefix='crawler-run-')
    try:
        params_file(params, os.path.join(work, 'params.yaml'))
        plan = system.plan(os.path.join(work, 'params.yaml'), namespace, fast=args.fast,
                           record=recording, log_level=args.log_level,
                           robot_odom=args.robot_odom or '',
                           robot_commands=args.robot_commands or '',
                           commands_output=params['commands.output'],
                           recorder_topics=params['recorder.topics'])
    except BaseException:   # bad input (exit 2): nothing ran, nothing to keep
        shutil.rmtree(work, ignore_errors=True)
        raise
    budget = args.timeout or (30.0 + (2.0 if args.fast else 1.5) * cycles * stroke.period)
    deadline = time.monotonic() + budget
    listener = harness.Listener('crawler_run')
    rows = listener.watch_progress(namespace)
    twin = robot.TwinWatch(listener, namespace) if args.robot_odom else None
    system_ = harness.Harness(work, harness.loopback_env(), listener)
    refusal = clock_taken(listener) if args.fast else ''
    if refusal:
        system_.close()
        shutil.rmtree(work, ignore_errors=True)   # no node was started
        print(f'crawler run: error: {refusal}', file=sys.stderr)
        return 2
    failure = ''
    previous = {sig: signal.signal(sig, _interrupt) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        failure = system_.start_plan(plan, odom=args.robot_odom,
                                     ready=lambda: robot.wait_for_robot(args, listener,
                                                                        recording=recording))
        if not failure:
            failure = system_.wait(lambda: all(c in rows for c in range(1, cycles + 1)),
                                   max(0.0, deadline - time.monotonic()),
                                   f'cycles 1..{cycles} on {namespace}/progress')
        if twin is not None:
            twin.settle(listener, rows)
            if failure and rows:
                # a robot may lose a cycle: only none judged at all is a failure
                print(f'crawler run: {failure}', file=sys.stderr)
                failure = ''
    except Interrupted as signalled:
        failure = f'stopped by {signalled}'
    finally:
        # a second signal must not cut the stop short: the nodes would be orphaned
        for sig in previous:
            signal.signal(sig, signal.SIG_IGN)
        system_.close()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    refusal = simulator_refusal(system_)
    if refusal:
        print(f'crawler run: error: {refusal} (logs in {work})', file=sys.stderr)
        return 2
    failure = failure or next(iter(system_.failures()), '')
    table = [tables.cycle_row(c, float(v['t_start']), float(v['t_end']),
                              float(v['measured']), float(v['predicted']))
             for c, v in sorted(rows.items())]
    if args.json:
        document = tables.json_document(params, prediction, table)
        if twin is not None:
            document.update(twin.document())
        print(json.dumps(document, indent=2))
    else:
        mode = 'fast (sim time)' if args.fast else 'real time'
        print(tables.format_table(table, prediction, f'crawler run, {mode}: '
                                  + cli.header(params, stroke)))
        for line in twin.lines() if twin is not None else ():
            print(line)
    if recording:
        print(f'bag: {params["recorder.output"]}', file=sys.stderr)
    # the bag holds every stamped sample up to the last cycle, or the run fails (exit 3)
    from crawler_ros.bag.completeness import check_run
    complete = not recording or check_run(params['recorder.output'], not failure, sys.stderr)
    if failure:
        print(f'crawler run: error: {failure} (logs in {work})', file=sys.stderr)
        return 1
    if not complete:
        print(f'crawler run: the logs are in {work}', file=sys.stderr)
        return 3
    # a run that went well leaves nothing behind: its logs and params file are for failures
    shutil.rmtree(work, ignore_errors=True)
    return 0
