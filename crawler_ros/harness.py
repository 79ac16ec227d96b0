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
The process harness: start the nodes, wait for their matches, stop them in order.

Written once for `crawler run`, `crawler bench`, scripts/soak.py and the tests. A
`Listener` is a private rclpy context in this process (progress rows, /diagnostics
statuses, the graph); a `Harness` starts executables of the ament index as processes
(each with its log file, in a session of its own), waits on conditions while watching
that none died, and stops them: the recorder last, so it sees the others' final messages.
"""

import fcntl
import os
import signal
import subprocess
import tempfile
import time
from typing import Any, Callable, Collection, Dict, IO, List, Optional, Tuple, Union

from crawler_ros import dds, system
from crawler_ros.core.contract import (ContractError, CycleResult, pairs_dict, stamp_ns,
                                       status_pairs)
import yaml


# Test runs and scripts take a ROS domain of 50..101, shells from env.sh one of 1..49
# (docs/testing.md, "Domains"). Fast DDS's ports are 7400 + 250 d + 10 (+1) + 2 i for
# participant i; Linux's ephemeral ports start at 32768, so d <= 101 keeps ids up to 53
# clear of them (ROS advises 0..101), and a taken port cannot collide with a test's.
DOMAINS = range(50, 102)
SHELL_DOMAINS = range(1, 50)


def claim_domain(seed: int, avoid: Collection[int] = ()) -> Optional[Tuple[int, IO[str]]]:
    """
    Claim a free ROS domain of DOMAINS: (domain, lock), the lock file held while we run.

    Two runs on this machine never share a domain. None if every domain is taken.
    """
    for step in range(len(DOMAINS)):
        domain = DOMAINS[(seed + step) % len(DOMAINS)]
        if domain in avoid:
            continue
        lock = open(os.path.join(tempfile.gettempdir(), f'crawler_ros-domain-{domain}.lock'),
                    'w')
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            lock.close()
            continue
        return domain, lock
    return None


class InstallError(Exception):
    """The package is not installed where the harness looks (one line: what to do)."""


def executable(name: str) -> str:
    """
    Return `<prefix>/lib/crawler_ros/<name>`, as `ros2 run crawler_ros <name>` finds it.

    Args:
        name: the executable.

    Returns:
        Its path.

    Raises:
        InstallError: the package is not in the ament index, or the executable is missing.
    """
    from ament_index_python.packages import get_package_prefix, PackageNotFoundError
    try:
        prefix = get_package_prefix(system.PACKAGE)
    except PackageNotFoundError:
        raise InstallError('crawler_ros is not in the ament index (AMENT_PREFIX_PATH): '
                           'source env.sh or install/setup.bash') from None
    path = os.path.join(prefix, 'lib', system.PACKAGE, name)
    if not os.access(path, os.X_OK):
        raise InstallError(f'executable {path} is missing: rebuild with colcon build')
    return path


def params_file(params: Dict[str, Any], path: str) -> None:
    """Write a ROS 2 params file (/** for every node) holding the resolved parameters."""
    tree = {}
    for name, value in params.items():
        group, key = name.split('.', 1)
        tree.setdefault(group, {})[key] = value
    with open(path, 'w') as stream:
        yaml.safe_dump({'/**': {'ros__parameters': tree}}, stream, sort_keys=True)


def loopback_env(domain: Optional[Union[int, str]] = None) -> Dict[str, str]:
    """Return this process's environment with DDS on loopback (and a domain if none is set)."""
    env = dds.use_profile(dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST'))
    if domain is not None:
        env['ROS_DOMAIN_ID'] = str(domain)
    env.setdefault('ROS_DOMAIN_ID', '0')
    return env


def command(process: system.Process) -> List[str]:
    """Return the command line that starts one process of a plan."""
    return [executable(process.executable), '--ros-args', *process.ros_arguments()]


class Listener:
    """A private rclpy context here: the crawlers' progress and diagnostics, the graph."""

    def __init__(self, name: str = 'crawler_harness'):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.rclpy = rclpy
        self.context = rclpy.context.Context()
        dds.use_profile()  # Fast DDS reads it once, at this process's first participant
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.rows = {}        # namespace -> {cycle: CycleResult}
        self.progress = []    # (monotonic time, namespace, CycleResult)
        self.statuses = []    # (monotonic time, name, level, message, values)
        self.malformed = 0    # statuses dropped: not of their record's form
        self._diagnostics = False

    def watch_progress(self,
                       namespace: str = system.DEFAULT_NAMESPACE) -> Dict[int, CycleResult]:
        """
        Collect `<namespace>/progress`.

        Args:
            namespace: the crawler's namespace.

        Returns:
            The dict its cycles go into: {cycle: CycleResult}. `progress` gets (monotonic
            time, namespace, CycleResult) too; a malformed status is counted in `malformed`.
        """
        from diagnostic_msgs.msg import DiagnosticArray
        from crawler_ros.nodes.qos import PROGRESS_QOS
        rows = self.rows.setdefault(namespace, {})

        def on_progress(msg: DiagnosticArray) -> None:
            """Keep each well-formed cycle status; count the others."""
            for status in msg.status:
                try:
                    result = CycleResult.from_pairs(status_pairs(status),
                                                    stamp_ns(msg.header.stamp))
                except ContractError:
                    self.malformed += 1
                    continue
                self.progress.append((time.monotonic(), namespace, result))
                rows[result.cycle] = result
        self.node.create_subscription(DiagnosticArray, f'{namespace}/progress', on_progress,
                                      PROGRESS_QOS)
        return rows

    def watch_diagnostics(self) -> None:
        """Collect every status on /diagnostics (once): (time, name, level, message, values)."""
        from diagnostic_msgs.msg import DiagnosticArray
        if self._diagnostics:
            return
        self._diagnostics = True

        def on_diagnostics(msg: DiagnosticArray) -> None:
            """Keep each well-formed status with its key/value pairs; count the others."""
            for s in msg.status:
                try:
                    values = pairs_dict(status_pairs(s), s.name)
                except ContractError:
                    self.malformed += 1
                    continue
                self.statuses.append((time.monotonic(), s.name, s.level, s.message, values))
        self.node.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, 100)

    def spin(self, seconds: float) -> None:
        """Handle what arrives within `seconds` [s] (at most one callback)."""
        self.executor.spin_once(timeout_sec=seconds)

    def subscribers(self, topic: str) -> int:
        """Count the subscribers of `topic` in the graph."""
        return self.node.count_subscribers(topic)

    def publishers(self, topic: str) -> int:
        """Count the publishers of `topic` in the graph."""
        return self.node.count_publishers(topic)

    def publisher_nodes(self, topic: str) -> List[str]:
        """Fully qualified names of the nodes publishing `topic` (this one excluded)."""
        return sorted(f'{i.node_namespace.rstrip("/")}/{i.node_name}'
                      for i in self.node.get_publishers_info_by_topic(topic)
                      if i.node_name != self.node.get_name())

    def close(self) -> None:
        """Shut the executor, the node and the private context down."""
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.context)


class Harness:
    """
    Processes started here, by name; waits that notice a dead one; an ordered stop.

    `codes` holds each process's exit code (or 'killed after T s') once stopped: the
    result is written once, by `stop`.
    """

    def __init__(self, work: str, env: Optional[Dict[str, str]] = None,
                 listener: Optional[Listener] = None):
        self.work = work
        self.env = env or loopback_env()
        self.listener = listener
        self.processes = {}   # name -> Popen, in start order
        self.codes = {}

    def start(self, name: str, args: List[str], log: Optional[str] = None,
              output: bool = False) -> subprocess.Popen:
        """
        Start `args` as `name`; its output goes to <work>/<log or name>.log (appended).

        `output`: stdout goes to <work>/<name>.out instead (`output(name)` reads it).
        """
        path = os.path.join(self.work, f'{log or name}.log')
        with open(path, 'a') as stream, open(
                os.path.join(self.work, f'{name}.out') if output else os.devnull, 'w') as out:
            process = subprocess.Popen(args, stdout=out if output else stream,
                                       stderr=subprocess.STDOUT if not output else stream,
                                       env=self.env, start_new_session=True)
        process.log_path = path
        self.processes[name] = process
        return process

    def output(self, name: str) -> str:
        """Return what process `name` (started with output=True) wrote on stdout."""
        with open(os.path.join(self.work, f'{name}.out')) as stream:
            return stream.read()

    def start_node(self, executable_name: str, ros_args: List[str],
                   name: Optional[str] = None) -> subprocess.Popen:
        """Start a node executable of the package with `--ros-args ros_args`."""
        return self.start(name or executable_name,
                          [executable(executable_name), '--ros-args', *ros_args])

    def dead(self, ignore: Collection[str] = ()) -> str:
        """'' while every process runs (but those in `ignore`), else which one ended."""
        for name, process in self.processes.items():
            if name not in ignore and process.poll() is not None:
                return f'{name} exited with {process.returncode}'
        return ''

    def wait(self, condition: Callable[[], bool], timeout: float, what: str,
             ignore: Collection[str] = ()) -> str:
        """Spin until `condition()`: '' then, else why not (timeout or a process ended)."""
        deadline = time.monotonic() + timeout
        while True:
            if self.listener is not None:
                self.listener.spin(0.05)
            else:
                time.sleep(0.05)
            if condition():
                return ''
            ended = self.dead(ignore)
            if ended:
                return f'{ended} while waiting for {what}'
            if time.monotonic() >= deadline:
                return f'{what}: not within {timeout:g} s'

    def matched(self, namespace: str, recording: bool, odom: Optional[str] = None) -> bool:
        """
        Tell whether the simulator, estimator (and recorder) read setpoints and odometry.

        `odom`: a robot's odometry, read by the estimator alone until the robot publishes.
        """
        need = 1 + bool(recording)
        return (self.listener.subscribers(f'{namespace}/setpoints') >= need
                and self.listener.subscribers(odom or f'{namespace}/odom')
                >= (need if odom is None else 1))

    def start_plan(self, processes: List[system.Process], timeout: float = 30.0,
                   suffix: str = '', odom: Optional[str] = None,
                   ready: Optional[Callable[[], str]] = None) -> str:
        """
        Start a plan stage by stage, each once the previous is matched; '' or why not.

        `ready()`, if given, is asked too before a later stage ('' or why not).
        """
        namespace = processes[0].namespace
        recording = any(p.executable == 'recorder' for p in processes)
        for index, stage in enumerate(system.stages(processes)):
            if index:
                failure = self.wait(lambda: self.matched(namespace, recording, odom), timeout,
                                    f'the readers of {namespace} to match')
                failure = failure or (ready() if ready else '')
                if failure:
                    return failure
            for process in stage:
                self.start(process.executable + suffix, command(process))
        return ''

    def stop(self, timeout: float = 15.0,
             names: Optional[Collection[str]] = None) -> Dict[str, Union[int, str]]:
        """
        SIGINT the processes (all, or `names`), the recorder last; kill what outlives timeout.

        A stopped (SIGSTOP) process is continued first, so it can see the SIGINT.
        """
        chosen = [n for n in self.processes if names is None or n in names]
        last = [n for n in chosen if n.startswith(system.STOPPED_LAST)]
        for batch in ([n for n in chosen if n not in last], last):
            for name in batch:
                process = self.processes[name]
                if process.poll() is None:
                    process.send_signal(signal.SIGCONT)
                    process.send_signal(signal.SIGINT)
            deadline = time.monotonic() + timeout
            for name in batch:
                process = self.processes[name]
                try:
                    self.codes[name] = process.wait(max(0.1, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    process.kill()
                    process.wait()
                    self.codes[name] = f'killed after {timeout:g} s'
        return {n: self.codes[n] for n in chosen}

    def kill(self, name: str, sig: int = signal.SIGKILL) -> float:
        """Send `sig` to one process (SIGKILL: and reap it); return the monotonic time."""
        process = self.processes[name]
        process.send_signal(sig)
        if sig == signal.SIGKILL:
            process.wait(10)
        return time.monotonic()

    def close(self, timeout: float = 15.0) -> Dict[str, Union[int, str]]:
        """Stop whatever still runs and close the listener; the exit codes."""
        codes = self.stop(timeout)
        if self.listener is not None:
            self.listener.close()
            self.listener = None
        return codes

    def failures(self) -> List[str]:
        """Return the processes whose exit was not clean (0, or -SIGINT)."""
        return [f'{n} ended with {c}' for n, c in self.codes.items()
                if c not in (0, -signal.SIGINT)]
