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
`crawler identify BAG [BAG ...]`: fit the substrate's friction law to measured cycles.

Each bag's odometry (the robot's: `--odom TOPIC`) is cut into cycles as the estimator
cuts it (core.estimation), each cycle tagged with the stroke in force; the cycles of
all bags are fitted together, every model they admit, and compared
(core.comparison.identified_law); the next experiment keeps to the hardware limits
recorded in the bags (or `--params`, `--set`) and to the sensor their odometry shows.
Nothing here imports rclpy.
"""

import json
import sys

from crawler_ros.bag.errors import BagError


def observations(path, odom_topic=None, clock_offset: float = 0.0):
    """
    Return (cycles as fit observations, the configured friction or None) of one bag.

    The gait and config come from the bag's own namespace (bag.names), the odometry from
    `odom_topic`, by default the odom of that namespace.
    """
    found, configured, _ = read_bag(path, odom_topic, clock_offset)
    return found, configured


def read_bag(path, odom_topic=None, clock_offset: float = 0.0):
    """
    Return (observations, configured friction or None, SeenOdometry or None) of one bag.

    As `observations`, plus the sensor its odometry shows (core.sensor.seen).
    """
    from crawler_ros.bag.names import namespace_of, topic as ns_topic
    from crawler_ros.bag.reader import read_messages, summary
    from crawler_ros.core import params as schema
    from crawler_ros.core.estimation import CycleTracker
    from crawler_ros.core.schedule import NS
    from crawler_ros.core.sensor import seen

    info = summary(path)
    namespace = namespace_of(info)
    gait_topic, config_topic = ns_topic(namespace, 'gait'), ns_topic(namespace, 'config')
    odom_topic = odom_topic or ns_topic(namespace, 'odom')
    names = {t.name for t in info.topics}
    if odom_topic not in names:
        raise BagError(f'bag {info.path} has no {odom_topic} (--odom names the robot odometry '
                       'topic)')
    tracker = CycleTracker()
    friction, configured = schema.build_friction(schema.DEFAULTS), None
    results, stamps, positions = [], [], []
    offset = int(round(clock_offset * NS))
    topics = [odom_topic, gait_topic, config_topic]
    present = [t for t in topics if t in names]
    for topic, _, _, msg in read_messages(info.path, present):
        if topic == odom_topic:
            stamp = int(msg.header.stamp.sec) * NS + int(msg.header.stamp.nanosec) + offset
            x = float(msg.pose.pose.position.x)
            if not stamps or stamp > stamps[-1]:
                stamps.append(stamp)
                positions.append(x)
            results += tracker.add(stamp, x, friction)
        elif topic == gait_topic:
            try:
                results += tracker.set_gait(json.loads(msg.data), friction)
            except (ValueError, KeyError, TypeError):
                continue
        elif configured is None:
            try:
                configured = schema.build_friction(dict(schema.DEFAULTS,
                                                        **json.loads(msg.data)))
            except (ValueError, TypeError):
                continue
    if not tracker.epochs:
        raise BagError(f'bag {info.path} has no usable {gait_topic}: the strokes are unknown')
    found = []
    for result in results:
        # the cycle ends at stamp_ns (exact): its epoch began before that
        end = result['stamp_ns'] - 1
        gait = tracker.epochs[max(s for s in tracker.epochs if s <= end)]
        found.append({'params': gait.params, 'measured': result['measured'],
                      'uncertainty': result['uncertainty'], 'cycle': result['cycle'],
                      'bag': str(info.path)})
    try:
        odometry = seen(stamps, positions)
    except ValueError:
        odometry = None  # too few samples to say what the sensor is
    return found, configured, odometry


def add_parser(verbs):
    verb = verbs.add_parser(
        'identify', help='fit the friction law (its ratios) to the measured cycles of bags',
        description='Fit every friction model (2.1) the cycles measured in one or more bags '
        'admit (dry, newtonian, bingham), normalised (tau_minus + tau_plus = 1 with a yield '
        'part, else mu_minus + mu_plus = 1), and compare them by their residuals with the '
        'degrees of freedom counted; 95 %% intervals, residuals, and the stroke within the '
        "hardware's limits and the sensor's rate that would shrink the widest interval most. "
        'See docs/real-robot.md for what is identifiable.')
    verb.add_argument('bags', nargs='+', metavar='BAG', help='bag directories')
    verb.add_argument('--odom', metavar='TOPIC',
                      help="the odometry topic (default: odom in the bag's namespace)")
    verb.add_argument('--model', choices=('dry', 'newtonian', 'bingham'),
                      help='law to report (default: the one the comparison prefers)')
    verb.add_argument('--clock-offset', type=float, default=0.0, metavar='S',
                      help='seconds added to the odometry stamps (estimator.clock_offset)')
    verb.add_argument('--params', metavar='FILE',
                      help='ROS 2 params file whose commands.* limits bound the next '
                      'experiment (over the limits recorded in the bags)')
    verb.add_argument('--set', metavar='NAME=VALUE', action='append', default=[],
                      help='one hardware limit, e.g. --set commands.max_rate=0.5 (over '
                      '--params and the bags)')
    verb.add_argument('--json', action='store_true', help='print JSON instead of text')
    verb.set_defaults(func=cmd_identify)


def hardware_limits(args, cycles) -> dict:
    """Return the limits: the strictest recorded in the bags, then --params, then --set."""
    from crawler_ros.core import hardware
    from crawler_ros.core import params as schema

    recorded = {}
    for cycle in cycles:
        for name in hardware.LIMITS:
            if name in cycle['params']:
                value = float(cycle['params'][name])
                strictest = max if name == 'commands.min_length' else min
                recorded[name] = strictest(recorded.get(name, value), value)
    limits = hardware.limits_of(recorded)
    if args.params:
        limits.update({k: float(v) for k, v in schema.load_file(args.params).items()
                       if k in hardware.LIMITS})
    for text in args.set:
        name, value = schema.parse_assignment(text)
        if name not in hardware.LIMITS:
            raise schema.ParamError(f'--set takes a hardware limit ({", ".join(hardware.LIMITS)}'
                                    f'), got {name}')
        limits[name] = float(schema.check_value(name, value))
    return limits


def cmd_identify(args) -> int:
    from crawler_ros.core import params as schema
    from crawler_ros.core.comparison import identified_law

    cycles, configured, odometry = [], None, None
    try:
        for bag in args.bags:
            found, friction, seen = read_bag(bag, args.odom, args.clock_offset)
            cycles += found
            configured = configured or friction
            if seen is not None:
                odometry = seen if odometry is None else odometry.merged(seen)
        limits = hardware_limits(args, cycles)
    except (BagError, schema.ParamError) as error:
        print(f'crawler identify: error: {error}', file=sys.stderr)
        return 2
    if not cycles:
        print('crawler identify: error: no cycle closed in the bags (too few samples at the '
              'boundaries, or no gait)', file=sys.stderr)
        return 2
    result = identified_law(cycles, args.model, configured, limits, odometry)
    if args.model and not result.fitted:
        print(f'crawler identify: error: {result.reason}', file=sys.stderr)
        return 2
    if args.json:
        print(result.to_json(indent=2))
        return 0
    print(format_fit(result, len(args.bags)))
    return 0


def format_fit(result, bags: int) -> str:
    """Return the text of an IdentifiedLaw: the law, the comparison, the experiments."""
    lines = [f'model: {result.model} ({result.cycles} cycles from {bags} bag(s)), ']
    if result.fitted:
        lines[0] += 'normalised law with 95 % intervals:'
        configured = result.configured or {}
        for name, coefficient in result.law.items():
            extra = f'   configured {configured[name]!r}' if name in configured else ''
            lines.append(f'  {name:<10} {coefficient.shown()}{extra}')
        lines.append(f'residual rms: {result.residual_rms:.3g} m')
    else:
        lines[0] += f'not identifiable: {result.reason}'
    if result.comparison is not None:
        lines += format_comparison(result.comparison)
    following = result.next_experiment
    if following is not None:
        lines.append(format_next(following))
    return '\n'.join(lines)


def format_comparison(comparison) -> list:
    """Return the comparison's lines: each model's chi2, the verdict, the separation."""
    noise = ("the cycles' stated uncertainties" if comparison.noise == 'stated'
             else 'the scatter of the residuals')
    if comparison.noise == 'stated' and comparison.noise_scale and comparison.noise_scale > 1:
        noise += f' x {comparison.noise_scale ** 0.5:.3g} (the residuals scatter more)'
    lines = [f'models compared (noise from {noise}; {comparison.residual_dof} residual dof):']
    for score in comparison.models:
        if not score.admitted:
            lines.append(f'  {score.model:<10} not admitted: {score.reason}')
            continue
        what = 'chi2' if comparison.noise == 'stated' else 'residual sum of squares'
        unit = '' if comparison.noise == 'stated' else ' m^2'
        note = '' if score.identified else f' ({score.reason})'
        lines.append(f'  {score.model:<10} {what} {score.chi2:.4g}{unit} with '
                     f'{score.coefficients} coefficient(s){note}')
    lines.append(comparison.verdict)
    separation = comparison.separation
    if separation is not None:
        told = ' and '.join(separation.models)
        if separation.possible:
            settings = ' '.join(f'{k}={v!r}' for k, v in separation.params.items())
            lines.append(f'to tell {told} apart: {separation.reason}: {settings}')
        else:
            lines.append(f'{told}: {separation.reason}')
    return lines


def format_next(following) -> str:
    """Return the next experiment's line, with what bounded it."""
    text = (f'next experiment: {following.cycles} cycle(s) of {following.gait_type} with '
            f'gait.amplitude={following.amplitude!r} gait.period={following.period!r}')
    bounds = []
    limit = following.limits.get('commands.max_rate')
    if following.peak_rate is not None:
        bounds.append(f'peak rate {following.peak_rate:.4g} m/s' + (
            f' <= commands.max_rate {limit!r}' if limit is not None else
            ', no commands.max_rate known: --set it'))
    if following.samples_per_cycle is not None:
        bounds.append(f'{following.samples_per_cycle:.0f} odometry samples a cycle at the '
                      f'{following.limits["odometry.rate"]:.4g} Hz seen (period >= '
                      f'{following.limits["odometry.min_period"]:.3g} s), per-cycle '
                      f'uncertainty about {following.uncertainty:.2g} m')
    if bounds:
        text += ' (' + '; '.join(bounds) + ')'
    return (text + f' would take the sd of {following.coefficient} from '
            f'{following.sd_now:.3g} to about {following.sd_after:.3g} (linearised)')
