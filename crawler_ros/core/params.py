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
The parameters of docs/interfaces.md: one schema for the nodes and the command line (no ROS).

A params file is a ROS 2 one (`/**:` then `ros__parameters:`, nested keys become
dotted names). Values are checked like rclpy checks them (a double needs a decimal
point) plus the cross-field rules of the paper (delta < L, epsilon > -1, h > 1, ...).
"""

from dataclasses import dataclass
import math
from typing import Any, Tuple

import numpy as np
import yaml

from . import strokes
from .frames import frame_problem
from .friction import Friction

GAIT_TYPES = ('breathing', 'constant_length', 'composite_stride', 'square_wave',
              'peristaltic_wave', 'polygon', 'loop')
STORAGES = ('mcap', 'sqlite3')
# the designer's objectives (crawler_ros.design.evaluate.OBJECTIVES)
OBJECTIVES = ('speed', 'displacement', 'efficiency')


class ParamError(ValueError):
    """A parameter value or file that cannot be used; the message names it."""


@dataclass(frozen=True)
class Spec:
    """One parameter: default (its type is the parameter's), description, range."""

    name: str
    default: object
    description: str
    low: float = None
    high: float = None
    choices: tuple = None
    read_only: bool = False


def _d(name, default, description, low=None, high=None, **kw):
    return Spec(name, default, description, low, high, **kw)


SPECS = {s.name: s for s in (
    _d('body.length', 1.0, 'reference length L [m]', 0.0, None),
    _d('body.segments', 1, 'number of actuated segments N', 1, 100000, read_only=True),
    _d('friction.tau_minus', 3.0, 'yield force per length against motion towards -x, '
       'tau_- [N/m]', 0.0, None),
    _d('friction.tau_plus', 1.0, 'yield force per length against motion towards +x, '
       'tau_+ [N/m]', 0.0, None),
    _d('friction.mu_minus', 0.0, 'viscous coefficient for motion towards -x, mu_- [N s/m^2]',
       0.0, None),
    _d('friction.mu_plus', 0.0, 'viscous coefficient for motion towards +x, mu_+ [N s/m^2]',
       0.0, None),
    _d('gait.type', 'breathing', 'stroke: ' + ', '.join(GAIT_TYPES), choices=GAIT_TYPES),
    _d('gait.period', 1.0, 'period T of breathing, constant_length, composite_stride, '
       'polygon, loop [s]', 0.0, None),
    _d('gait.amplitude', 0.1, 'peak length change delta [m]; negative = contraction'),
    _d('gait.segment_fraction', 0.5, 'constant_length: L_1 / L', 0.0, 1.0),
    _d('gait.stride_delta', 0.1, 'composite stride delta [m] (section 3.3)', 0.0, None),
    _d('gait.stride_lambda', 0.2, 'composite stride lambda [m] (section 3.3)', 0.0, None),
    _d('gait.stride_h', 2.0, 'composite stride scale h > 1 (section 3.3)', 1.0, None),
    _d('gait.wave_epsilon', 0.2, 'wave strain epsilon > -1, != 0 (section 4)', -1.0, None),
    _d('gait.wave_width', 0.25, 'square wave width delta < L, or peristaltic wavelength [m]',
       0.0, None),
    _d('gait.wave_speed', 1.0, 'wave speed c [m/s]', 0.0, None),
    _d('gait.vertices', [0.0], 'polygon, loop: vertices in shape space, flattened K x N [m]'),
    _d('gait.leg_durations', [0.0], 'loop: the duration of each of its K legs [s], summing '
       'to gait.period'),
    _d('gait.cycles', 0, 'cycles to run; 0 = forever', 0, 1000000000),
    _d('gait.rate', 200.0, 'setpoints per second', 0.0, 1.0e6),
    _d('gait.wait_readers', 1, 'start once this many setpoint readers (a listening '
       'controller counts one) are matched', 1, 1000),
    _d('sim.fast', False, 'fast mode: sim time on /clock, as fast as the simulator keeps up',
       read_only=True),
    # the simulator's REP 105 frames, named as diff_drive_controller names them
    _d('frames.odom_frame_id', 'odom', 'odometry frame: parent of base_link on /tf, '
       'header.frame_id of the odometry and markers', read_only=True),
    _d('frames.base_frame_id', 'base_link', 'body frame at x1: child on /tf and the odometry '
       'child_frame_id', read_only=True),
    _d('frames.tf_frame_prefix', '', 'prefix of both frame ids (r1 gives r1/odom); empty = none',
       read_only=True),
    _d('frames.publish_tf', True, 'publish odom -> base_link on /tf (as enable_odom_tf of '
       'diff_drive_controller)', read_only=True),
    _d('estimator.tolerance', 0.01, 'relative error above which a cycle is a WARN',
       0.0, None),
    # the live loop (docs/design.md, "The live loop"): the designer node
    _d('designer.objective', 'speed', 'what the designs maximise: speed, displacement or '
       'efficiency', choices=OBJECTIVES),
    _d('designer.min_gain', 0.05, 'the predicted relative gain over the running stroke a '
       'switch needs', 0.0, None),
    _d('designer.max_width', 0.2, "the widest 95 % interval of the identified law's free "
       'coefficients, relative to max(|value|, 1), that is designed for', 0.0, None),
    _d('designer.robust', True, "design for the low quantile over the law's intervals"),
    _d('designer.family', '', 'the one family searched (empty: all of them)',
       choices=('',) + GAIT_TYPES),
    _d('designer.restarts', 1, "restarts of each family's search (CMA-ES, IPOP)", 1, 10),
    # a real robot in the loop (docs/real-robot.md)
    _d('estimator.clock_offset', 0.0, 'seconds added to an odometry stamp to put it on the '
       'ROS clock (robot clock behind: positive)'),
    _d('estimator.use_receive_time', False, 'stamp odometry with its receive time, not its '
       'header stamp'),
    _d('commands.output', 'setpoints', 'what the gait generator sends besides setpoints: '
       'setpoints (nothing more), forward_command (Float64MultiArray on commands), '
       'joint_trajectory (JointTrajectory per cycle on joint_trajectory), or all',
       choices=('setpoints', 'forward_command', 'joint_trajectory', 'all')),
    _d('commands.joints', '', 'joint names of the actuators, one per segment, comma '
       'separated (empty: segment_0, segment_1, ...)'),
    _d('commands.zero_offset', 0.0, "segment length [m] at an actuator's zero: command = "
       'length - offset'),
    _d('commands.min_length', 0.0, 'shortest segment length the hardware reaches [m]', 0.0,
       None),
    _d('commands.max_length', 1.0e9, 'longest segment length the hardware reaches [m]', 0.0,
       None),
    _d('commands.max_rate', 1.0e9, 'fastest segment length rate the hardware reaches [m/s]',
       0.0, None),
    _d('commands.max_force', 1.0e9, 'largest internal force an actuator may carry [N], '
       'against the law in its own units (1e9: no limit)', 0.0, None),
    _d('emulator.rate', 87.0, 'emulated sensor: samples per second', 0.0, 1.0e4),
    _d('emulator.jitter', 0.3, 'emulated sensor: +- fraction of the sample interval', 0.0,
       0.99),
    _d('emulator.noise', 1.0e-4, 'emulated sensor: Gaussian noise, 1 sigma [m]', 0.0, None),
    _d('emulator.latency_min', 0.005, 'emulated sensor: shortest latency [s]', 0.0, None),
    _d('emulator.latency_max', 0.020, 'emulated sensor: longest latency [s]', 0.0, None),
    _d('emulator.drop', 0.02, 'emulated sensor: fraction of samples lost', 0.0, 0.99),
    _d('emulator.clock_offset', 0.0, 'emulated sensor: its clock minus the ROS clock [s]'),
    _d('emulator.point', 0.0, 'emulated sensor: the material point measured, X / L', 0.0,
       1.0),
    _d('emulator.seed', 0, 'emulated sensor: random seed', 0, 1000000000),
    _d('emulator.silent_at_rest', False, 'emulated sensor: no odometry before the first '
       'command (a robot whose odometry starts only when it first moves)'),
    _d('emulator.tau_minus', 3.0, "emulated robot's substrate: tau_- [N/m]", 0.0, None),
    _d('emulator.tau_plus', 1.0, "emulated robot's substrate: tau_+ [N/m]", 0.0, None),
    _d('emulator.mu_minus', 0.0, "emulated robot's substrate: mu_- [N s/m^2]", 0.0, None),
    _d('emulator.mu_plus', 0.0, "emulated robot's substrate: mu_+ [N s/m^2]", 0.0, None),
    _d('recorder.output', '', 'bag directory; empty = bags/<time>'),
    _d('recorder.storage', 'mcap', 'bag storage: mcap or sqlite3', choices=STORAGES),
    _d('recorder.topics', '', 'recorded beside the own namespace (and /clock with sim time): '
       'topics or namespaces ending in /, space-separated; * = every topic'),
    # rosbag2's --max-bag-size and --max-bag-duration; at most what an int64 holds (the
    # duration in nanoseconds)
    _d('recorder.max_bag_size', 0, 'bytes of a bag file before the next one is started; '
       '0 = no limit', 0, 2 ** 63 - 1),
    _d('recorder.max_bag_duration', 0, 'seconds of messages in a bag file before the next '
       'one is started; 0 = no limit', 0, (2 ** 63 - 1) // 10 ** 9),
)}

DEFAULTS = {name: spec.default for name, spec in SPECS.items()}
# strictly positive where the range says > low (a length or a period of zero is invalid)
_OPEN_LOW = {'body.length', 'gait.period', 'gait.stride_delta', 'gait.stride_lambda',
             'gait.stride_h', 'gait.wave_epsilon', 'gait.wave_width', 'gait.wave_speed',
             'gait.rate', 'gait.segment_fraction'}
_OPEN_HIGH = {'gait.segment_fraction'}
_FRAMES = {'frames.odom_frame_id', 'frames.base_frame_id', 'frames.tf_frame_prefix'}


def check_value(name: str, value: Any) -> Any:
    """Check one value against its spec; returns it or raises ParamError."""
    spec = SPECS.get(name)
    if spec is None:
        raise ParamError(f'unknown parameter {name!r}')
    expected = type(spec.default)
    if expected is list:
        if not isinstance(value, (list, tuple)) or not all(
                isinstance(v, float) for v in value):
            raise ParamError(f'{name} must be a list of doubles (with a decimal point), '
                             f'got {value!r}')
        if not all(math.isfinite(v) for v in value):
            raise ParamError(f'{name} must be finite, got {value!r}')
        return list(value)
    if type(value) is not expected:
        hint = ' (write it with a decimal point)' if expected is float and type(
            value) is int else ''
        raise ParamError(f'{name} must be of type {expected.__name__}, got '
                         f'{type(value).__name__} {value!r}{hint}')
    if expected is float and not math.isfinite(value):
        raise ParamError(f'{name} must be finite, got {value!r}')
    problem = name in _FRAMES and frame_problem(value, name == 'frames.tf_frame_prefix')
    if problem:
        raise ParamError(f'{name} {problem}, got {value!r}')
    if spec.choices is not None and value not in spec.choices:
        raise ParamError(f'{name} must be one of {", ".join(spec.choices)}, got {value!r}')
    if spec.low is not None:
        if value < spec.low or (name in _OPEN_LOW and value == spec.low):
            op = '>' if name in _OPEN_LOW else '>='
            raise ParamError(f'{name} must be {op} {spec.low}, got {value!r}')
    if spec.high is not None:
        if value > spec.high or (name in _OPEN_HIGH and value == spec.high):
            op = '<' if name in _OPEN_HIGH else '<='
            raise ParamError(f'{name} must be {op} {spec.high}, got {value!r}')
    return value


def _flatten(tree: dict, prefix: str = '') -> dict:
    flat = {}
    for key, value in tree.items():
        name = f'{prefix}{key}'
        if isinstance(value, dict):
            flat.update(_flatten(value, name + '.'))
        else:
            flat[name] = value
    return flat


def read_yaml(path: str, what: str) -> Tuple[Any, str]:
    """
    Return (document, text) of a YAML file; ParamError says why it cannot be read.

    Args:
        path: the file.
        what: what the file is, for the message ('params file', 'spec').
    """
    try:
        with open(path, encoding='utf-8') as stream:
            text = stream.read()
        return yaml.safe_load(text), text
    except OSError as error:
        raise ParamError(f'cannot read {what} {path}: {error.strerror}') from None
    except yaml.YAMLError as error:
        where = getattr(error, 'problem_mark', None)
        line = f' (line {where.line + 1})' if where is not None else ''
        raise ParamError(f'{what} {path} is not valid YAML{line}') from None
    except UnicodeDecodeError:
        raise ParamError(f'{what} {path} is not UTF-8 text') from None
    except YAML_VALUE_ERRORS as error:
        raise ParamError(f'{what} {path}: {_unbuildable(error)}') from None


def load_file(path: str) -> dict:
    """Flat parameters of a ROS 2 params file; unknown keys are named in the error."""
    document, _ = read_yaml(path, 'params file')
    if not isinstance(document, dict) or not document:
        raise ParamError(f'params file {path}: expected a mapping of node names')
    flat = {}
    for node, section in document.items():
        if not isinstance(section, dict) or 'ros__parameters' not in section:
            raise ParamError(f'params file {path}: section {node!r} has no ros__parameters')
        if not isinstance(section['ros__parameters'], dict):
            raise ParamError(f'params file {path}: {_name(node)}.ros__parameters is not a '
                             'mapping')
        flat.update(_flatten(section['ros__parameters']))
    flat.pop('use_sim_time', None)
    unknown = sorted(set(flat) - set(SPECS))
    if unknown:
        raise ParamError(f'params file {path}: unknown parameter(s) '
                         f'{", ".join(_name(n) for n in unknown)}')
    for name, value in flat.items():
        check_value(name, value)
    return flat


def parse_assignment(text: str) -> Tuple[str, Any]:
    """`name=value` from the command line; YAML scalar syntax, ints accepted for doubles."""
    name, sep, raw = text.partition('=')
    name = name.strip()
    if not sep or not name:
        raise ParamError(f'--set expects name=value, got {text!r}')
    if name not in SPECS:
        raise ParamError(f'unknown parameter {name!r}')
    try:
        value = yaml.safe_load(raw) if raw.strip() else ''
    except yaml.YAMLError:
        raise ParamError(f'cannot parse value of {name}: {raw!r}') from None
    except YAML_VALUE_ERRORS as error:
        raise ParamError(f'cannot parse value of {name}: {_unbuildable(error)}') from None
    expected = type(SPECS[name].default)
    try:
        return name, check_value(name, _coerce(expected, value, raw))
    except OverflowError:
        raise ParamError(f'{name}: {raw.strip()[:40]}... is too large for a double') from None


def _coerce(expected, value, raw: str):
    """Take what a command line means: an int for a double, `nan` as a float."""
    if expected is float and type(value) is int:
        value = float(value)
    if expected is float and isinstance(value, str):
        try:
            value = float(value)  # nan, inf: refused below as not finite, by name
        except ValueError:
            pass
    if expected is str and value is not None and not isinstance(value, str):
        value = raw.strip()
    if expected is list and isinstance(value, list):
        value = [float(v) if type(v) is int else v for v in value]
    return value


# What PyYAML's constructors raise on a tagged value they cannot build (`!!float x`), on
# nesting deeper than the stack, or on an int too large for a float.
YAML_VALUE_ERRORS = (ValueError, KeyError, AttributeError, TypeError, RecursionError,
                     OverflowError)


def _unbuildable(error: BaseException) -> str:
    if isinstance(error, RecursionError):
        return 'the YAML is nested too deeply'
    return f'a value YAML cannot build ({type(error).__name__})'


def _name(text) -> str:
    """Quote a name for a one-line message if it holds a line break or the like."""
    return text if isinstance(text, str) and text.isprintable() else repr(text)


def resolve(overrides: dict) -> dict:
    """Defaults updated with checked overrides, then checked as a whole (build it)."""
    params = dict(DEFAULTS)
    for name, value in overrides.items():
        params[name] = check_value(name, value)
    build_stroke(params)
    build_friction(params)
    return params


def build_friction(params: dict) -> Friction:
    """Build the friction law of friction.* (tau_minus, tau_plus, mu_minus, mu_plus)."""
    try:
        return Friction(params['friction.tau_minus'], params['friction.tau_plus'],
                        params['friction.mu_minus'], params['friction.mu_plus'])
    except ValueError as error:
        raise ParamError(str(error)) from None


def _need_segments(params, count, kind):
    if params['body.segments'] != count:
        raise ParamError(f'gait.type {kind} needs body.segments = {count}, '
                         f'got {params["body.segments"]}')


def build_stroke(params: dict) -> strokes.Stroke:
    """Build the stroke the parameters describe; ParamError names what is inconsistent."""
    return _finite(_construct(params))


def _construct(params: dict):
    kind = params['gait.type']
    length, segments = params['body.length'], params['body.segments']
    try:
        if kind == 'breathing':
            return strokes.Breathing(length, params['gait.amplitude'], params['gait.period'],
                                     segments)
        if kind == 'constant_length':
            _need_segments(params, 2, kind)
            return strokes.ConstantLength(length, params['gait.amplitude'],
                                          params['gait.period'],
                                          params['gait.segment_fraction'])
        if kind == 'composite_stride':
            _need_segments(params, 2, kind)
            return strokes.composite_stride(params['gait.stride_delta'],
                                            params['gait.stride_lambda'],
                                            params['gait.stride_h'], params['gait.period'])
        if kind == 'square_wave':
            return strokes.SquareWave(length, params['gait.wave_epsilon'],
                                      params['gait.wave_width'], params['gait.wave_speed'],
                                      segments)
        if kind == 'peristaltic_wave':
            return strokes.PeristalticWave(length, params['gait.wave_epsilon'],
                                           params['gait.wave_width'],
                                           params['gait.wave_speed'], segments)
        if kind == 'polygon':
            return strokes.Polygon(_vertices(params), params['gait.period'])
        if kind == 'loop':
            return _loop(params)
    except ParamError:
        raise
    except ValueError as error:
        raise ParamError(str(error)) from None
    raise ParamError(f'unknown gait.type {kind!r}')


def _vertices(params: dict) -> list:
    flat, segments = params['gait.vertices'], params['body.segments']
    if len(flat) % segments or len(flat) < 2 * segments:
        raise ParamError(f'gait.vertices must hold K >= 2 shapes of body.segments = '
                         f'{segments} lengths, got {len(flat)} values')
    return [flat[i:i + segments] for i in range(0, len(flat), segments)]


def _loop(params: dict):
    vertices, durations = _vertices(params), params['gait.leg_durations']
    stroke = strokes.Loop(vertices, durations)
    # the period is said twice (gait.period, the sum): a mismatch is a mistake, not a choice
    if not math.isclose(stroke.period, params['gait.period'], rel_tol=1e-9, abs_tol=0.0):
        raise ParamError(f'loop: gait.leg_durations sum to {stroke.period!r} s, gait.period '
                         f'is {params["gait.period"]!r} s: they must agree')
    return stroke


def _finite(stroke):
    """Refuse a stroke whose period or lengths overflow (each value finite, their sum not)."""
    if not (math.isfinite(stroke.period) and stroke.period > 0.0):
        raise ParamError(f'the {stroke.kind} stroke has period {stroke.period!r}: the '
                         'parameters are out of range')
    with np.errstate(all='ignore'):
        times = np.append(np.asarray(stroke.kinks(), dtype=float), stroke.period)
        lengths = np.asarray(stroke.lengths(times), dtype=float)
    if not (np.all(np.isfinite(lengths)) and np.all(lengths > 0.0)):
        raise ParamError(f'the {stroke.kind} stroke reaches non-finite or non-positive '
                         'lengths: the parameters are out of range')
    return stroke
