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
The running system, described once: its nodes, start order, parameters, remaps, namespace.

`crawler run` (crawler_ros.run, through crawler_ros.harness) and launch/crawler.launch.py
both build their processes from `plan()`, so they cannot disagree on what runs, in which
order and with which arguments. Nothing here imports rclpy or launch.

Time (docs/interfaces.md, "Time"): in fast mode the simulator is the clock's source (it
publishes /clock at each setpoint's stamp) and every other node uses sim time. One /clock
per graph: a second fast-mode crawler in the same ROS domain is refused (the simulator
exits with a one-line error; `crawler run --fast` checks before it starts anything).
"""

from dataclasses import dataclass, field
import re
from typing import Iterable, Optional, Tuple, Union

from crawler_ros.core.params import DEFAULTS, load_file, OBJECTIVES, ParamError

PACKAGE = 'crawler_ros'
DEFAULT_NAMESPACE = '/crawler'
LOG_LEVELS = ('debug', 'info', 'warn', 'error', 'fatal')


@dataclass(frozen=True)
class NodeSpec:
    """One node of the system: its executable, start stage and role."""

    executable: str
    # 0: started first; 1: once every stage-0 reader is matched (the setpoints' source)
    stage: int
    clock_source: bool = False   # fast mode: publishes /clock, does not use sim time
    switch: str = ''             # the launch argument / `crawler run` option that turns it off
    remaps: tuple = ()           # (from, to) pairs, relative to the namespace


NODES = (
    NodeSpec('recorder', 0, switch='record'),
    NodeSpec('estimator', 0),
    NodeSpec('simulator', 0, clock_source=True),
    # the live loop: off unless asked for (`adapt`)
    NodeSpec('designer', 0, switch='adapt'),
    NodeSpec('gait_generator', 1),
)
# Stopped last, after the others' final messages reached it.
STOPPED_LAST = ('recorder',)

# The launch file's arguments: name, default, description. `use_sim_time` '' follows `fast`.
LAUNCH_ARGUMENTS = (
    ('namespace', DEFAULT_NAMESPACE.strip('/'), 'ROS namespace of this crawler'),
    ('use_sim_time', '', 'sim time for every node but the clock source (default: as fast)'),
    ('params_file', '', 'ROS 2 params file for every node (default: config/crawler.yaml)'),
    ('log_level', 'info', f'log level of every node ({", ".join(LOG_LEVELS)})'),
    ('fast', 'false', 'sim time as fast as the simulator keeps up, /clock from it'),
    ('record', 'true', "record this crawler's namespace to a bag"),
    ('rviz', 'false', 'start rviz2 with share/crawler_ros/rviz/crawler.rviz'),
    ('robot_odom', '', "a real robot's odometry topic: the estimator reads it, the simulator "
     'runs beside it as the twin (twin/odom)'),
    ('robot_commands', '', 'with robot_odom: also send the stroke as ros2_control commands on '
     'this topic (commands.output)'),
    ('adapt', 'false', 'start the designer: design for the law identified and switch the gait '
     'when it gains enough (real time)'),
    ('objective', 'speed', 'with adapt: what the designs maximise (speed, displacement, '
     'efficiency)'),
)
RVIZ_CONFIG = ('rviz', 'crawler.rviz')   # under the package's share directory

_TOKEN = re.compile(r'^[A-Za-z_][A-Za-z0-9_]*$')


def namespace(text: str) -> str:
    """Make an absolute ROS namespace of `text` ('r1' -> '/r1'); one line if invalid."""
    tokens = [t for t in str(text).strip().split('/') if t]
    if not tokens or not all(_TOKEN.match(t) for t in tokens):
        raise ParamError(f'invalid namespace {text!r}: names of letters, digits and _ '
                         'separated by /, not starting with a digit')
    return '/' + '/'.join(tokens)


def flag(value: Union[bool, str]) -> bool:
    """Read a launch-style boolean ('true'/'false', any case) or a bool."""
    if isinstance(value, bool):
        return value
    text = str(value).strip().lower()
    if text in ('true', '1', 'yes', 'on'):
        return True
    if text in ('false', '0', 'no', 'off'):
        return False
    raise ParamError(f'not a boolean: {value!r} (true or false)')


def uses_sim_time(spec: NodeSpec, fast: bool, use_sim_time: Optional[bool] = None) -> bool:
    """Fast mode: every node but the clock's source. Else as asked (default: wall time)."""
    if fast:
        return not spec.clock_source
    return bool(use_sim_time)


@dataclass(frozen=True)
class Process:
    """One process to start: what launch_ros.actions.Node and `crawler run` both take."""

    spec: NodeSpec
    namespace: str
    params_file: str
    overrides: dict = field(default_factory=dict)
    log_level: str = 'info'
    extra_remaps: tuple = ()     # (from, to) pairs of this plan (a robot in the loop)

    @property
    def executable(self) -> str:
        """Return the node's executable, as `ros2 run crawler_ros` names it."""
        return self.spec.executable

    @property
    def remappings(self) -> list:
        """Return the (from, to) remaps: the node's, then this plan's."""
        return [tuple(pair) for pair in self.spec.remaps + self.extra_remaps]

    def ros_arguments(self) -> list:
        """Return the `--ros-args` of `ros2 run crawler_ros <executable>` for this process."""
        args = ['-r', f'__ns:={self.namespace}']
        for source, target in self.remappings:
            args += ['-r', f'{source}:={target}']
        args += ['--params-file', self.params_file]
        for name, value in self.overrides.items():
            args += ['-p', f'{name}:={_yaml(value)}']
        return args + ['--log-level', self.log_level]


def _yaml(value) -> str:
    return ('true' if value else 'false') if isinstance(value, bool) else str(value)


def plan(params_file: str, namespace_: str = DEFAULT_NAMESPACE,
         fast: Union[bool, str] = False, record: Union[bool, str] = True,
         use_sim_time: Union[bool, str, None] = None, log_level: str = 'info',
         robot_odom: str = '', robot_commands: str = '', params: Optional[dict] = None,
         adapt: Union[bool, str] = False, objective: str = 'speed') -> list:
    """
    Return the processes of one crawler, in start order (stage 0, then stage 1).

    `crawler run` and the launch file both call this, with the same inputs: the launch
    file's arguments are `crawler run`'s options.

    Args:
        params_file: the params file every node gets.
        namespace_: the crawler's namespace.
        fast: fast mode (a bool or a launch-style 'true'/'false').
        record: start the recorder.
        use_sim_time: None or '' follows `fast`.
        log_level: the nodes' log level.
        robot_odom: a real robot in the loop (robot_links), real time only.
        robot_commands: with `robot_odom`, the ros2_control command topic.
        params: the parameters in `params_file` (`crawler run` has them resolved); None
            reads what the plan needs of them (commands.output, recorder.topics) from the
            file, and only when a robot needs them.
        adapt: start the designer (real time only).
        objective: the designer's objective (designer.objective).

    Returns:
        The processes. Each gets, on top of the params file, `sim.fast` and `use_sim_time`,
        and what its part in the plan needs (gait.wait_readers, a robot's links).

    Raises:
        ParamError: one line naming the bad input.
    """
    fast = flag(fast)
    if robot_commands and not robot_odom:
        raise ParamError('robot_commands needs robot_odom')
    if robot_odom and fast:
        raise ParamError('robot_odom runs in real time: a robot cannot go fast')
    adapt = flag(adapt)
    if adapt and fast:
        raise ParamError('adapt runs in real time: a design takes seconds of wall time')
    if objective not in OBJECTIVES:
        raise ParamError(f'objective must be one of {", ".join(OBJECTIVES)}, got '
                         f'{objective!r}')
    follow = use_sim_time in (None, '')
    sim_time = fast if follow else flag(use_sim_time)
    if log_level not in LOG_LEVELS:
        raise ParamError(f'log level must be one of {", ".join(LOG_LEVELS)}, '
                         f'got {log_level!r}')
    switches = {'record': flag(record), 'adapt': adapt}
    if params is None:
        # read only when a robot's links need them: a plan without one needs no readable file
        needed = robot_odom and (robot_commands or switches['record'])
        params = load_file(params_file) if needed else {}
    commands_output = params.get('commands.output', DEFAULTS['commands.output'])
    recorder_topics = params.get('recorder.topics', DEFAULTS['recorder.topics'])
    chosen = namespace(namespace_)
    processes = []
    for spec in sorted(NODES, key=lambda s: s.stage):
        if spec.switch and not switches[spec.switch]:
            continue
        overrides = {'sim.fast': fast,
                     'use_sim_time': uses_sim_time(spec, fast, sim_time)}
        remaps, more = robot_links(spec.executable, robot_odom, robot_commands,
                                   commands_output, recorder_topics, switches['record'])
        if spec.executable == 'designer':
            more = dict(more, **{'designer.objective': objective})
        if spec.executable == 'gait_generator' and not robot_odom:
            # the simulator and our recorder matched first: a recorder matched late would
            # miss the start of the stroke, or all of it (a bag with no setpoints was seen)
            more = dict(more, **{'gait.wait_readers': 1 + int(switches['record'])})
        processes.append(Process(spec, chosen, params_file, dict(overrides, **more), log_level,
                                 remaps))
    return processes


def robot_links(executable: str, robot_odom: str, robot_commands: str,
                commands_output: str, recorder_topics: str = '',
                record: bool = False) -> Tuple[tuple, dict]:
    """
    Return (remaps, overrides) of one node with a robot in the loop; ((), {}) without one.

    The estimator reads the robot's odometry; the simulator runs beside the robot as its
    twin (node `twin`, publishing twin/odom and twin/joint_states); the gait generator also
    sends ros2_control commands on `robot_commands`; the recorder records both topics.
    """
    if not robot_odom:
        return (), {}
    if executable == 'estimator':
        return (('odom', robot_odom),), {}
    if executable == 'simulator':
        return (('__node', 'twin'), ('odom', 'twin/odom'),
                ('joint_states', 'twin/joint_states'), ('markers', 'twin/markers')), {}
    if executable == 'recorder':
        topics = ' '.join(t for t in (recorder_topics, robot_odom, robot_commands) if t)
        return (), {'recorder.topics': topics}
    if executable == 'gait_generator':
        # the twin, the robot (a setpoint reader or a controller) and the recorder matched
        # first: a robot matched late would miss the start of the stroke its twin follows
        wait = {'gait.wait_readers': 2 + int(bool(record))}
        if not robot_commands:
            return (), wait
        if commands_output in ('setpoints', 'forward_command'):
            return (('commands', robot_commands),), dict(wait, **{
                'commands.output': 'forward_command'})
        return ((('joint_trajectory', robot_commands),),
                dict(wait, **{'commands.output': commands_output}))
    return (), {}


def stages(processes: Iterable[Process]) -> list:
    """Group a plan by start stage: [[stage 0 processes], [stage 1 processes]]."""
    found = sorted({p.spec.stage for p in processes})
    return [[p for p in processes if p.spec.stage == s] for s in found]
