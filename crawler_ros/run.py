"""
`crawler run`: the nodes as separate processes, found where `ros2 run` looks.

Starts recorder, estimator and simulator, waits until they are matched on the graph,
then the gait generator; waits for the cycles on /crawler/progress, stops every
process with SIGINT and prints the per-cycle table (or the JSON of `simulate`).
"""

import json
import os
import signal
import subprocess
import sys
import tempfile
import time

from crawler_ros import cli, tables
from crawler_ros.core import params as schema
import yaml

NODES = ('recorder', 'estimator', 'simulator', 'gait_generator')


def add_parser(verbs):
    run = verbs.add_parser('run', help='start the four nodes as processes, run N cycles, '
                           'print the table, leave the bag')
    cli._params_arguments(run)
    run.add_argument('--bag', metavar='DIR', help='bag directory (default bags/<time>)')
    run.add_argument('--storage', choices=schema.STORAGES, help='bag storage (default mcap)')
    run.add_argument('--no-bag', action='store_true', help='do not record')
    run.add_argument('--fast', action='store_true',
                     help='sim time: as fast as the simulator keeps up, /clock from it')
    run.add_argument('--timeout', type=float, metavar='S',
                     help='give up after S seconds (default: from the cycles and period)')
    run.set_defaults(func=cmd_run)


def executable(name: str) -> str:
    """`<prefix>/lib/crawler_ros/<name>`, as `ros2 run crawler_ros <name>` finds it."""
    from ament_index_python.packages import get_package_prefix, PackageNotFoundError
    try:
        prefix = get_package_prefix('crawler_ros')
    except PackageNotFoundError:
        raise schema.ParamError('crawler_ros is not in the ament index (AMENT_PREFIX_PATH): '
                                'source env.sh or install/setup.bash') from None
    path = os.path.join(prefix, 'lib', 'crawler_ros', name)
    if not os.access(path, os.X_OK):
        raise schema.ParamError(f'executable {path} is missing: rebuild with colcon build')
    return path


def params_file(params: dict, path: str):
    """Write a ROS 2 params file (/** for every node) holding the resolved parameters."""
    tree = {}
    for name, value in params.items():
        group, key = name.split('.', 1)
        tree.setdefault(group, {})[key] = value
    with open(path, 'w') as stream:
        yaml.safe_dump({'/**': {'ros__parameters': tree}}, stream, sort_keys=True)


class Watcher:
    """A private rclpy context that reads /crawler/progress and the graph."""

    def __init__(self):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from diagnostic_msgs.msg import DiagnosticArray
        from crawler_ros.nodes.common import PROGRESS_QOS
        self.rclpy = rclpy
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('crawler_run', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.rows = {}
        self.node.create_subscription(DiagnosticArray, '/crawler/progress', self._on_progress,
                                      PROGRESS_QOS)

    def _on_progress(self, msg):
        for status in msg.status:
            values = {kv.key: kv.value for kv in status.values}
            try:
                self.rows[int(values['cycle'])] = values
            except (KeyError, ValueError):
                pass

    def spin(self, seconds: float):
        self.executor.spin_once(timeout_sec=seconds)

    def subscribers(self, topic: str) -> int:
        return self.node.count_subscribers(topic)

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.context)


def _start(name, args, log_dir, env):
    log = open(os.path.join(log_dir, f'{name}.log'), 'w')
    process = subprocess.Popen([executable(name), '--ros-args', *args], stdout=log,
                               stderr=subprocess.STDOUT, env=env, start_new_session=True)
    process.log_path = log.name
    log.close()
    return process


def _stop(processes, timeout: float = 15.0):
    """
    SIGINT the nodes, the recorder last (it must see their final messages).

    What does not stop in time is killed, and reported as such.
    """
    codes = {}
    nodes = [p for p in processes if p[0] != 'recorder']
    for batch in (nodes, [p for p in processes if p[0] == 'recorder']):
        for name, process in batch:
            if process.poll() is None:
                process.send_signal(signal.SIGINT)
        deadline = time.monotonic() + timeout
        for name, process in batch:
            try:
                codes[name] = process.wait(max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
                codes[name] = f'killed after {timeout} s'
    return codes


class Interrupted(Exception):
    """SIGINT or SIGTERM reached `crawler run`: stop the nodes it started, then exit."""


def _interrupt(signum, frame):
    raise Interrupted(signal.Signals(signum).name)


def _wait_matched(watcher, processes, recording: bool, deadline: float) -> str:
    """Wait until the simulator, estimator (and recorder) listen; '' or what is missing."""
    need = {'/crawler/setpoints': 1 + recording, '/crawler/odom': 1 + recording}
    while time.monotonic() < deadline:
        watcher.spin(0.1)
        for name, process in processes:
            if process.poll() is not None:
                return f'{name} exited with {process.returncode} during start-up'
        if all(watcher.subscribers(t) >= n for t, n in need.items()):
            return ''
    return 'nodes did not appear on the graph in time'


def cmd_run(args) -> int:
    params = cli.resolve_params(args)
    cycles = params['gait.cycles']
    params['sim.fast'] = bool(args.fast)
    recording = not args.no_bag and os.path.exists(os.path.join(
        os.path.dirname(executable('crawler')), 'recorder'))
    if args.storage:
        params['recorder.storage'] = args.storage
    if recording:
        bag = args.bag or params['recorder.output'] or os.path.join(
            'bags', time.strftime('%Y%m%d-%H%M%S'))
        params['recorder.output'] = os.path.abspath(bag)
    stroke, friction = schema.build_stroke(params), schema.build_friction(params)
    prediction = cli.prediction_dict(stroke, friction)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    env.setdefault('ROS_DOMAIN_ID', '0')
    work = tempfile.mkdtemp(prefix='crawler-run-')
    params_file(params, os.path.join(work, 'params.yaml'))
    common_args = ['--params-file', os.path.join(work, 'params.yaml')]
    sim_time = ['-p', 'use_sim_time:=true'] if args.fast else []
    budget = args.timeout or (30.0 + (2.0 if args.fast else 1.5) * cycles * stroke.period)
    deadline = time.monotonic() + budget
    watcher = Watcher()
    processes, failure = [], ''
    previous = {sig: signal.signal(sig, _interrupt) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        for name in NODES[:-1]:
            if name == 'recorder' and not recording:
                continue
            extra = sim_time if name in ('recorder', 'estimator') else []
            processes.append((name, _start(name, common_args + extra, work, env)))
        failure = _wait_matched(watcher, processes, recording, time.monotonic() + 30.0)
        if not failure:
            processes.append(('gait_generator', _start('gait_generator', common_args, work,
                                                       env)))
            failure = _wait_cycles(watcher, processes, cycles, deadline)
    except Interrupted as signalled:
        failure = f'stopped by {signalled}'
    finally:
        # a second signal must not cut the stop short: the nodes would be orphaned
        for sig in previous:
            signal.signal(sig, signal.SIG_IGN)
        codes = _stop(processes)
        watcher.close()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    for name, code in codes.items():
        if code not in (0, -signal.SIGINT) and not failure:
            failure = f'{name} ended with {code}'
    rows = [tables.cycle_row(c, float(v['t_start']), float(v['t_end']),
                             float(v['measured']), float(v['predicted']))
            for c, v in sorted(watcher.rows.items())]
    if args.json:
        print(json.dumps(tables.json_document(params, prediction, rows), indent=2))
    else:
        mode = 'fast (sim time)' if args.fast else 'real time'
        print(tables.format_table(rows, prediction, f'crawler run, {mode}: '
                                  + cli.header(params, stroke)))
    if recording:
        print(f'bag: {params["recorder.output"]}', file=sys.stderr)
    # the bag holds every stamped sample up to the last cycle, or the run fails (exit 3)
    from crawler_ros.bag.completeness import check_run
    complete = not recording or check_run(params['recorder.output'], not failure, sys.stderr)
    if failure:
        print(f'crawler run: error: {failure} (logs in {work})', file=sys.stderr)
        return 1
    return 0 if complete else 3


def _wait_cycles(watcher, processes, cycles: int, deadline: float) -> str:
    while time.monotonic() < deadline:
        watcher.spin(0.05)
        if all(c in watcher.rows for c in range(1, cycles + 1)):
            return ''
        for name, process in processes:
            if process.poll() is not None:
                return f'{name} died with exit code {process.returncode}'
    missing = [c for c in range(1, cycles + 1) if c not in watcher.rows]
    return f'cycle(s) {missing} not reported before the timeout'
