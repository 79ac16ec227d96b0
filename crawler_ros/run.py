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
once they are matched, the gait generator. `run()` waits for the cycles on
<namespace>/progress and stops every process with SIGINT (the recorder last); `finish()`
checks the bag and gives the exit code. Plain values in, records out: the verb
(verbs/run.py) prints.
"""

from dataclasses import dataclass, field
import os
import shutil
import signal
import sys
import tempfile
import time
from typing import Optional, TextIO, Tuple

from crawler_ros import harness, robot, system, tables
from crawler_ros.core import params as schema

# Fast mode: how long [s] to look for another /clock source before starting (discovery).
CLOCK_LOOK = 0.5


@dataclass(frozen=True)
class RunRequest:
    """
    What `crawler run` is asked to do.

    Attributes:
        params: every parameter, resolved (inputs.resolve_params).
        fast: sim time, as fast as the simulator keeps up.
        namespace: the crawler's ROS namespace.
        log_level: the nodes' log level.
        timeout: give up after this many seconds (None: from the cycles and the period).
        robot_odom: a real robot's odometry topic ('' without a robot).
        robot_commands: with a robot, the ros2_control command topic ('' for none).
        record: record a bag.
        bag: the bag directory (None: recorder.output, else bags/<time>).
        storage: the bag's storage (None: recorder.storage).
        max_bag_size: bytes of a bag file before the next (None: recorder.max_bag_size).
        max_bag_duration: seconds of a bag file before the next (None: likewise).
    """

    params: dict
    fast: bool = False
    namespace: str = system.DEFAULT_NAMESPACE
    log_level: str = 'info'
    timeout: Optional[float] = None
    robot_odom: str = ''
    robot_commands: str = ''
    record: bool = True
    bag: Optional[str] = None
    storage: Optional[str] = None
    max_bag_size: Optional[int] = None
    max_bag_duration: Optional[int] = None


@dataclass
class RunOutcome:
    """
    What a run did.

    Attributes:
        params: the parameters as run (sim.fast, recorder.output and .storage set).
        prediction: the paper's prediction (tables.prediction_dict).
        stroke: the stroke run.
        work: the directory of the nodes' logs and params file.
        rows: the cycles reported, {cycle: CycleResult}.
        twin: with a robot, the twin's deviations and the running summary (robot.TwinWatch).
        failure: why the run failed ('' if it did not).
        refusal: why it was refused (a second /clock source: exit 2), '' if it was not.
        recording: a bag was recorded (to params['recorder.output']).
        notes: what the verb says before the table (with a robot: its first cycle may go
            unjudged).
        recorder_error: the recorder's ERROR on /diagnostics, '' if it said none.
    """

    params: dict
    prediction: dict
    stroke: object
    work: str
    rows: dict = field(default_factory=dict)
    twin: Optional[robot.TwinWatch] = None
    failure: str = ''
    refusal: str = ''
    recording: bool = False
    notes: list = field(default_factory=list)
    recorder_error: str = ''


class Interrupted(Exception):
    """SIGINT or SIGTERM reached `crawler run`: stop the nodes it started, then exit."""


def _interrupt(signum, frame):
    raise Interrupted(signal.Signals(signum).name)


def clock_taken(listener: harness.Listener, seconds: float = CLOCK_LOOK) -> str:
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


def simulator_refusal(processes: harness.Harness) -> str:
    """Return the fast-mode simulator's own refusal (a clock found after our look), or ''."""
    process = processes.processes.get('simulator')
    if process is None or process.returncode != 2:
        return ''
    with open(process.log_path) as log:
        return next((line.split('error: ', 1)[-1].strip() for line in log
                     if 'one clock per graph' in line), '')


def run_params(request: RunRequest) -> dict:
    """
    Return the parameters as the nodes get them.

    Args:
        request: the run asked for.

    Returns:
        Its parameters with sim.fast, the bag's storage and file limits as asked, and when
        recording recorder.output (absolute; default bags/<time>).

    Raises:
        ParamError: a file limit out of range.
    """
    params = dict(request.params, **{'sim.fast': bool(request.fast)})
    if request.storage:
        params['recorder.storage'] = request.storage
    for name in ('max_bag_size', 'max_bag_duration'):
        value = getattr(request, name)
        if value is not None:
            params[f'recorder.{name}'] = schema.check_value(f'recorder.{name}', value)
    if request.record:
        bag = request.bag or params['recorder.output'] or os.path.join(
            'bags', time.strftime('%Y%m%d-%H%M%S'))
        params['recorder.output'] = os.path.abspath(bag)
    return params


def plan_for(request: RunRequest, params: dict, params_path: str) -> list:
    """
    Return the processes of a run: system.plan() given every input the run has.

    Args:
        request: the run asked for.
        params: its parameters (run_params), written to `params_path`.
        params_path: the params file the nodes get.

    Returns:
        The plan (system.Process, in start order).
    """
    return system.plan(params_path, request.namespace, fast=request.fast,
                       record=request.record, log_level=request.log_level,
                       robot_odom=request.robot_odom, robot_commands=request.robot_commands,
                       params=params)


def prepare(request: RunRequest) -> Tuple['RunOutcome', list]:
    """
    Check the request and write the nodes' params file; nothing is started.

    Args:
        request: the run asked for.

    Returns:
        (the outcome to fill, the plan).

    Raises:
        ParamError: bad input (nothing is left behind).
    """
    params = run_params(request)
    stroke, friction = schema.build_stroke(params), schema.build_friction(params)
    outcome = RunOutcome(params, tables.prediction_dict(stroke, friction), stroke,
                         tempfile.mkdtemp(prefix='crawler-run-'), recording=request.record)
    try:
        path = os.path.join(outcome.work, 'params.yaml')
        harness.params_file(params, path)
        return outcome, plan_for(request, params, path)
    except BaseException:   # bad input (exit 2): nothing ran, nothing to keep
        shutil.rmtree(outcome.work, ignore_errors=True)
        raise


def run(request: RunRequest) -> RunOutcome:
    """
    Start the plan, wait for every cycle on <namespace>/progress, stop the processes.

    Args:
        request: the run asked for.

    Returns:
        What it did; `finish` checks the bag and gives the exit code.
    """
    outcome, plan = prepare(request)
    namespace = system.namespace(request.namespace)
    budget = request.timeout or (30.0 + (2.0 if request.fast else 1.5)
                                 * outcome.params['gait.cycles'] * outcome.stroke.period)
    deadline = time.monotonic() + budget
    listener = harness.Listener('crawler_run')
    outcome.rows = listener.watch_progress(namespace)
    outcome.twin = robot.TwinWatch(listener, namespace) if request.robot_odom else None
    # the recorder's health: a deaf one that cannot heal fails the run
    listener.watch_diagnostics()
    processes = harness.Harness(outcome.work, harness.loopback_env(), listener)
    outcome.refusal = clock_taken(listener) if request.fast else ''
    if outcome.refusal:
        processes.close()
        shutil.rmtree(outcome.work, ignore_errors=True)   # no node was started
        return outcome
    previous = {sig: signal.signal(sig, _interrupt) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        outcome.failure = _drive(request, outcome, plan, processes, listener, deadline)
    except Interrupted as signalled:
        outcome.failure = f'stopped by {signalled}'
    finally:
        # a second signal must not cut the stop short: the nodes would be orphaned
        for sig in previous:
            signal.signal(sig, signal.SIG_IGN)
        processes.close()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    outcome.refusal = simulator_refusal(processes)
    outcome.recorder_error = recorder_error(listener, namespace)
    outcome.failure = (outcome.failure or next(iter(processes.failures()), '')
                       or outcome.recorder_error)
    return outcome


def recorder_error(listener: harness.Listener, namespace: str) -> str:
    """Return the last ERROR the recorder said on /diagnostics (a deaf one), or ''."""
    from crawler_ros.nodes.diagnostics import ERROR
    name = f'{namespace}/recorder: bag'
    said = [message for _, status, level, message, _ in listener.statuses
            if status == name and level == ERROR]
    return f'the recorder said: {said[-1]}' if said else ''


def _drive(request: RunRequest, outcome: RunOutcome, plan: list, processes: harness.Harness,
           listener: harness.Listener, deadline: float) -> str:
    """Start the plan and wait for the cycles: '' or why not."""
    namespace, cycles = system.namespace(request.namespace), outcome.params['gait.cycles']
    failure = processes.start_plan(plan, odom=request.robot_odom or None,
                                   ready=lambda: robot.wait_for_robot(
                                       request.robot_odom, namespace, listener,
                                       timeout=min(robot.MATCH_TIMEOUT,
                                                   max(0.0, deadline - time.monotonic())),
                                       recording=request.record))
    rows = outcome.rows
    if request.robot_odom and not failure:
        outcome.notes.append(robot.UNJUDGED_FIRST)
    # a robot's cycle may go unjudged (none at rest before the first): done at the last
    done = ((lambda: cycles in rows) if request.robot_odom else
            (lambda: all(c in rows for c in range(1, cycles + 1))))
    if not failure:
        failure = processes.wait(done, max(0.0, deadline - time.monotonic()),
                                 f'cycles 1..{cycles} on {namespace}/progress')
    if outcome.twin is not None:
        outcome.twin.settle(listener, rows)
        if failure and rows:
            # a robot may lose a cycle: only none judged at all is a failure
            print(f'crawler run: {failure}', file=sys.stderr)
            failure = ''
    return failure


def finish(outcome: RunOutcome, out: TextIO = sys.stderr) -> int:
    """
    Say how the run ended, check its bag and clean up; return the exit code.

    Args:
        outcome: what `run` did.
        out: where the lines go (stderr).

    Returns:
        0 done; 1 a failure (takes precedence over 3); 2 refused (a second /clock
        source); 3 the bag is incomplete. The work directory is removed after 0.
    """
    from crawler_ros.bag.completeness import check_run
    if outcome.refusal:
        logs = f' (logs in {outcome.work})' if os.path.isdir(outcome.work) else ''
        print(f'crawler run: error: {outcome.refusal}{logs}', file=out)
        return 2
    bag = outcome.params['recorder.output']
    if outcome.recording:
        print(f'bag: {bag}', file=out)
    # the bag holds every stamped sample up to the last cycle, or the run fails (exit 3)
    complete = not outcome.recording or check_run(bag, not outcome.failure, out)
    if outcome.failure:
        print(f'crawler run: error: {outcome.failure} (logs in {outcome.work})', file=out)
        return 1
    if not complete:
        print(f'crawler run: the logs are in {outcome.work}', file=out)
        return 3
    # a run that went well leaves nothing behind: its logs and params file are for failures
    shutil.rmtree(outcome.work, ignore_errors=True)
    return 0
